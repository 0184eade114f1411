/*
 * Cortex-M4F test image (QEMU mps2-an386, semihosting): the reference run of
 * golden_run.h (its text is diffed against the host's), then what a step costs:
 * instructions per step from SysTick under `-icount shift=0` (calibrated with a loop of
 * known length), and the stack used by init and by a step (stack painting).
 *
 * Built with -DTRACE_STEPS=N instead, it only runs N steps and exits, for the
 * instruction count from QEMU's execution trace over two run lengths.
 */
#include <stdint.h>

#include "golden_run.h"
#include "semihost.h"

#ifndef DESIGN_INIT
#error "define DESIGN_INIT to the generated init function (e.g. arso_design_init)"
#endif

/* The measured window: steps [BENCH_FIRST, BENCH_LAST) of the sample table. */
#ifndef BENCH_FIRST
#define BENCH_FIRST 100
#endif
#ifndef BENCH_LAST
#define BENCH_LAST 300
#endif

static float table_x[BENCH_LAST], table_i[BENCH_LAST];
static float x_hat[ARSO_NX];

static void fill_table(void) {
    for (uint32_t k = 0; k < BENCH_LAST; k++) golden_sample(k, &table_x[k], &table_i[k]);
}

static void run_steps(uint32_t first, uint32_t last) {
    for (uint32_t k = first; k < last; k++) (void)arso_step(table_x[k], table_i[k], x_hat);
}

#ifdef TRACE_STEPS

int main(void) {
    fill_table();
    if (DESIGN_INIT() != ARSO_OK) return 1;
    run_steps(0, TRACE_STEPS);
    return 0;
}

#else

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define PAINT 0xA5C3A5C3u
#define CALIBRATION_LOOPS 1000000u

extern uint32_t _sstack;

static void emit(const char *line) { semihost_write(line); }

static void emit_value(const char *label, uint32_t value, const char *unit) {
    char line[120];
    char *p = golden_put_text(line, label);
    p = golden_put_u32(p, value);
    p = golden_put_text(p, unit);
    golden_put_text(p, "\n")[0] = '\0';
    emit(line);
}

/* Ticks elapsed between two reads of the 24-bit down-counter. */
static uint32_t ticks_between(uint32_t start, uint32_t end) { return (start - end) & 0xFFFFFFu; }

/* SysTick ticks for 2 * CALIBRATION_LOOPS instructions (a subs/bne loop) */
static uint32_t calibrate(void) {
    uint32_t n = CALIBRATION_LOOPS;
    uint32_t start = SYST_CVR;
    __asm volatile("1:\n\tsubs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    return ticks_between(start, SYST_CVR);
}

static inline uint32_t *stack_pointer(void) {
    uint32_t *sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

/* Fills the free stack below the caller's frame with PAINT (a macro, so that it has no
 * frame of its own to paint over). */
#define PAINT_STACK()                                                                                                  \
    do {                                                                                                               \
        volatile uint32_t *cell = &_sstack;                                                                            \
        uint32_t *limit = stack_pointer() - 16;                                                                        \
        while (cell < limit) *cell++ = PAINT;                                                                          \
    } while (0)

/* Bytes between `top` and the lowest word no longer painted. */
static uint32_t stack_used(const uint32_t *top) {
    const volatile uint32_t *cell = &_sstack;
    while (cell < top && *cell == PAINT) cell++;
    return (uint32_t)((const uint8_t *)top - (const volatile uint8_t *)cell);
}

int main(void) {
    fill_table();
    /* Stack of the configuration call. */
    uint32_t *top = stack_pointer();
    PAINT_STACK();
    int32_t code = DESIGN_INIT();
    uint32_t init_stack = stack_used(top);
    if (code != ARSO_OK) {
        emit("FAIL: design init\n");
        return 1;
    }
    /* The reference run (diffed against the host's output). */
    if (golden_run(DESIGN_INIT, emit) != 0) return 1;
    emit("--- measurements (not compared)\n");
    emit_value("stack of arso_init (through the generated init): ", init_stack, " bytes");
    /* Stack of one step. */
    (void)arso_reset();
    PAINT_STACK();
    (void)arso_step(table_x[0], table_i[0], x_hat);
    emit_value("stack of arso_step: ", stack_used(top), " bytes");

    /* Instructions per step: SysTick counts processor-clock ticks, and under -icount the
     * clock advances a fixed amount per instruction; the loop gives the ratio. */
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* processor clock, no interrupt, enabled */
    uint32_t calibration = calibrate();
    (void)arso_reset();
    run_steps(0, BENCH_FIRST);
    uint32_t start = SYST_CVR;
    run_steps(BENCH_FIRST, BENCH_LAST);
    uint32_t ticks = ticks_between(start, SYST_CVR);
    uint32_t steps = BENCH_LAST - BENCH_FIRST;
    /* instructions per step = ticks / steps * (2 * loops / calibration), in tenths. In f32
     * (exact to far below a tenth at these magnitudes), so that the harness pulls in no 64-bit
     * division from compiler_builtins, which would count as the library's flash. */
    float per_step = (float)ticks * (2.0f * (float)CALIBRATION_LOOPS) / ((float)calibration * (float)steps);
    uint32_t tenths = (uint32_t)(per_step * 10.0f + 0.5f);
    emit_value("systick ticks per 2000000 loop instructions: ", calibration, "");
    emit_value("systick ticks over the measured steps: ", ticks, "");
    char line[120];
    char *p = golden_put_text(line, "instructions per step (systick, steps ");
    p = golden_put_u32(p, BENCH_FIRST);
    p = golden_put_text(p, "..");
    p = golden_put_u32(p, BENCH_LAST);
    p = golden_put_text(p, "): ");
    p = golden_put_u32(p, (uint32_t)(tenths / 10u));
    p = golden_put_text(p, ".");
    p = golden_put_u32(p, (uint32_t)(tenths % 10u));
    golden_put_text(p, "\n")[0] = '\0';
    emit(line);
    /* The combined step of state feedback (linked here so that check_panic.py walks it too):
     * its stack, with a law of unit reference gain and integral action. */
    static const float actuator_gain[2] = {0.0f, 0.0f};
    static float law_gain[ARSO_NX];
    float current;
    if (arso_feedback_init(actuator_gain, law_gain, 1.0f, 0.0f, NULL) != ARSO_OK) {
        emit("FAIL: arso_feedback_init\n");
        return 1;
    }
    /* With integral action (zero output row): the stack of the integrating step. */
    if (arso_feedback_integral(law_gain, 1.0f, 1e-3f, NULL) != ARSO_OK) {
        emit("FAIL: arso_feedback_integral\n");
        return 1;
    }
    (void)arso_reset();
    PAINT_STACK();
    (void)arso_control_step(table_x[0], 0.0f, &current, x_hat);
    emit_value("stack of arso_control_step: ", stack_used(top), " bytes");
    /* arso_set_bounds and a second init (replacing a running configuration in place), last,
     * so that nothing above runs with these bounds. */
    static const arso_bounds_t wide = {-1.0f, 1.0f, -100.0f, 100.0f};
    PAINT_STACK();
    code = arso_set_bounds(&wide);
    emit_value("stack of arso_set_bounds: ", stack_used(top), " bytes");
    PAINT_STACK();
    int32_t again = DESIGN_INIT();
    emit_value("stack of re-init (arso_init of a configured estimator): ", stack_used(top), " bytes");
    if (code != ARSO_OK || again != ARSO_OK) {
        emit("FAIL: arso_set_bounds or the second init\n");
        return 1;
    }
    emit_value("static estimator (arso_footprint): ", arso_footprint(), " bytes");
    return 0;
}

#endif
