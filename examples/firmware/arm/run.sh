#!/usr/bin/env bash
# make firmware-arm: builds the firmware library for the Cortex-M4F (thumbv7em-none-eabihf)
# with Debian's Rust (installed here if missing), links a bare-metal test image per design
# size and runs it in QEMU (mps2-an386, semihosting). Fails unless, for every size:
#   - the ARM output equals the host f32 run bit for bit (diff of the two texts);
#   - the instructions per step from SysTick under -icount and from QEMU's execution trace
#     over two run lengths agree within 1 %;
#   - arso_step, arso_control_step, arso_feedback_init, arso_feedback_integral, arso_init,
#     arso_reset and arso_set_bounds cannot reach a panic symbol in the linked image, at
#     every shipped profile.
# It prints flash, RAM and stack use, and the estimated cycles per step.
#
# Usage: run.sh PYTHON [SIZE ...]   (PYTHON: an interpreter with arso installed)
# ARSO_ARM_FEATURES=stability-check builds the library with that feature and the designs
# with ARSO_INIT_REQUIRE_STABLE (not part of `make test`; for its figures in docs/firmware.md).
set -euo pipefail

PYTHON=${1:?usage: run.sh PYTHON [SIZE ...]}
shift
SIZES=${*:-8 9}
HERE=$(cd "$(dirname "$0")" && pwd)
FW=$(dirname "$HERE")
OUT=$FW/target/arm
HOST_CC=${HOST_CC:-gcc}
TARGET=thumbv7em-none-eabihf
# The profiles shipped in examples/firmware/Cargo.toml: each is built, run and checked for
# panics with the first size; the other sizes run with the first profile only.
PROFILES=${ARSO_ARM_PROFILES:-release}
FEATURES=${ARSO_ARM_FEATURES:-}
TRACE_FIRST=100
TRACE_LAST=300

# --- Tools: Debian's Rust (with the ARM backend and the std source for build-std), the
# GNU Arm toolchain with newlib's headers, and QEMU. Installed only when missing.
PACKAGES="rustc-web cargo-web rust-web-src gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"
missing=""
for p in $PACKAGES; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    echo "firmware-arm: installing$missing"
    if [ "$(id -u)" -ne 0 ]; then
        echo "firmware-arm: need root to install$missing (or install them by hand)" >&2
        exit 1
    fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
fi
DEB_RUSTC=/usr/bin/rustc
DEB_CARGO=/usr/bin/cargo
QEMU_VERSION=$(qemu-system-arm --version | head -n 1)

mkdir -p "$OUT"
ARSO_CHECK_ON_TARGET=$([ "$FEATURES" = stability-check ] && echo 1 || echo 0) \
    "$PYTHON" "$HERE/make_designs.py" "$OUT/designs" $SIZES

# Builds the ARM library for ARSO_NX=$1 at profile $2 into $OUT/lib/; prints its path.
build_arm() {
    local nx=$1 profile=$2
    # build-std needs the unstable -Z flags, which RUSTC_BOOTSTRAP unlocks on Debian's
    # stable compiler; rustflags come from examples/firmware/.cargo/config.toml.
    # (cargo reads that file from the working directory, hence the cd).
    (cd "$FW" && env RUSTC=$DEB_RUSTC RUSTC_BOOTSTRAP=1 ARSO_NX="$nx" \
        $DEB_CARGO build --quiet --profile "$profile" --target $TARGET \
        -Z build-std=core,compiler_builtins -Z build-std-features=compiler-builtins-mem \
        --target-dir "$OUT/cargo-arm" ${FEATURES:+--features "$FEATURES"} >&2)
    mkdir -p "$OUT/lib"
    cp "$OUT/cargo-arm/$TARGET/$profile/libarso_firmware.a" "$OUT/lib/libarso_firmware-nx$nx-$profile.a"
    echo "$OUT/lib/libarso_firmware-nx$nx-$profile.a"
}

ARM_CFLAGS="-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c11 -O2 -Wall -Wextra -Werror
    -ffreestanding -ffp-contract=off -ffunction-sections -fdata-sections"

# Links the test image: link_arm OUTPUT DESIGN_DIR LIBRARY [CFLAGS...] (one object per
# source, so that the linker map tells the design's constants from the harness).
link_arm() {
    local out=$1 design=$2 lib=$3
    shift 3
    local obj=$out.obj
    mkdir -p "$obj"
    local flags=($ARM_CFLAGS "$@" -I"$FW/include" -I"$FW/c" -I"$HERE" -I"$design"
        -DDESIGN_HEADER='"arso_design.h"' -DDESIGN_INIT=arso_design_init)
    for src in "$HERE/startup.c" "$HERE/semihost.c" "$HERE/test_arm.c" "$design/arso_design.c"; do
        arm-none-eabi-gcc "${flags[@]}" -c "$src" -o "$obj/$(basename "$src" .c).o"
    done
    arm-none-eabi-gcc $ARM_CFLAGS "$obj"/*.o "$lib" -nostdlib -T "$HERE/link.ld" -Wl,--gc-sections \
        -Wl,-z,noexecstack -Wl,-Map="$out.map" -lgcc -o "$out"
}

run_qemu() {
    timeout 300 qemu-system-arm -M mps2-an386 -display none -monitor none -serial none -chardev stdio,id=semihost \
        -semihosting-config enable=on,target=native,chardev=semihost -icount shift=0 -kernel "$@"
}

first_size=${SIZES%% *}
for nx in $SIZES; do
    design=$OUT/designs/nx$nx
    profiles=$PROFILES
    [ "$nx" = "$first_size" ] || profiles=${PROFILES%% *}
    echo "=== $nx states ($(grep -o 'method: [^;]*' "$design/arso_design.h" | head -n 1))"

    # Host reference: the same run on x86-64 with the host build of the library.
    ARSO_NX=$nx cargo build --quiet --release --locked --manifest-path "$FW/Cargo.toml" --target-dir "$OUT/cargo-host" \
        ${FEATURES:+--features "$FEATURES"}
    $HOST_CC -std=c11 -O2 -Wall -Wextra -Werror -ffp-contract=off -I"$FW/include" -I"$FW/c" -I"$design" \
        -DDESIGN_HEADER='"arso_design.h"' -DDESIGN_INIT=arso_design_init \
        "$FW/c/host_golden.c" "$design/arso_design.c" "$OUT/cargo-host/release/libarso_firmware.a" \
        -o "$OUT/host-nx$nx"
    "$OUT/host-nx$nx" > "$OUT/host-nx$nx.txt"
    # Generated code for another size is refused at run time by this library.
    for other in $SIZES; do
        [ "$other" != "$nx" ] || continue
        $HOST_CC -std=c11 -O2 -Wall -Wextra -Werror -I"$FW/include" -I"$OUT/designs/nx$other" \
            -DDESIGN_HEADER='"arso_design.h"' "$FW/c/host_size_check.c" "$OUT/designs/nx$other/arso_design.c" \
            "$OUT/cargo-host/release/libarso_firmware.a" -o "$OUT/size-check-nx$nx"
        "$OUT/size-check-nx$nx"
        break
    done

    for profile in $profiles; do
        lib=$(build_arm "$nx" "$profile")
        elf=$OUT/test-nx$nx-$profile.elf
        link_arm "$elf" "$design" "$lib"
        echo "--- profile $profile"
        # No path from arso_step to a panic, in the image as linked (opt_table.sh reports
        # other opt-levels' panic paths instead of failing on them).
        "$PYTHON" "$HERE/check_panic.py" "$elf" arso_step arso_control_step arso_feedback_init arso_feedback_integral \
            arso_init arso_reset arso_set_bounds ||
            [ -n "${ARSO_ARM_REPORT_PANICS:-}" ]
        run_qemu "$elf" > "$OUT/arm-nx$nx-$profile.txt"
        sed '/^--- measurements/,$d' "$OUT/arm-nx$nx-$profile.txt" > "$OUT/arm-nx$nx-$profile.compare.txt"
        if ! diff -u "$OUT/host-nx$nx.txt" "$OUT/arm-nx$nx-$profile.compare.txt"; then
            echo "FAIL: ARM output differs from the host f32 run ($nx states, $profile)" >&2
            exit 1
        fi
        echo "bit-exact: ARM x_hat of every step equals the host f32 run ($(head -n 1 "$OUT/host-nx$nx.txt"))"
        sed -n '/^--- measurements/,$p' "$OUT/arm-nx$nx-$profile.txt" | tail -n +2

        # Instructions per step from the execution trace: one translation block per
        # instruction (-singlestep), every one logged (nochain), two run lengths.
        for steps in $TRACE_FIRST $TRACE_LAST; do
            link_arm "$OUT/trace-nx$nx-$profile-$steps.elf" "$design" "$lib" -DTRACE_STEPS=$steps \
                -DBENCH_LAST=$TRACE_LAST
            run_qemu "$OUT/trace-nx$nx-$profile-$steps.elf" -singlestep -d exec,nochain \
                -D "$OUT/trace-nx$nx-$profile-$steps.log"
        done
        "$PYTHON" "$HERE/trace_count.py" "$OUT/trace-nx$nx-$profile-$TRACE_LAST.elf" \
            "$OUT/trace-nx$nx-$profile-$TRACE_FIRST.log" "$OUT/trace-nx$nx-$profile-$TRACE_LAST.log" \
            $((TRACE_LAST - TRACE_FIRST)) "$OUT/arm-nx$nx-$profile.txt"
        rm -f "$OUT"/trace-nx$nx-$profile-*.log
        "$PYTHON" "$HERE/footprint.py" "$elf" "$elf.map" "$OUT/arm-nx$nx-$profile.txt"
    done
done
echo "firmware-arm: passed ($QEMU_VERSION)"
