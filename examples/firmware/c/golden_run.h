/*
 * The reference run shared by the host and the Cortex-M4F test image: the same design
 * (DESIGN_HEADER, written by arso.to_c), the same samples and the same text, so that
 * `diff` of the two outputs checks the ARM arithmetic against the host's bit for bit.
 *
 * The samples use integer arithmetic and single float operations only (no libm, no
 * contraction when built with -ffp-contract=off), so they are identical on both machines.
 * The run covers accepted, rejected (NaN encoder, k = 700) and clamped (k = 800, if the
 * design has bounds) samples.
 */
#ifndef GOLDEN_RUN_H
#define GOLDEN_RUN_H

#include <stdint.h>
#include <string.h>

#include DESIGN_HEADER

#define GOLDEN_STEPS 1000

typedef void (*golden_emit_t)(const char *line);

/* Encoder position (m) and current (A) of sample k, 0 <= k < GOLDEN_STEPS. */
static inline void golden_sample(uint32_t k, float *x_a, float *i_a) {
    /* Triangle of period 400 samples, +-1 mm, on a 1 um encoder grid. */
    int32_t phase = (int32_t)(k % 400u);
    int32_t tri = (phase < 200 ? phase : 400 - phase) - 100;
    *x_a = (float)(tri * 10) * 1e-6f;
    /* Current: a square wave of period 250 samples plus uniform noise from an LCG. */
    uint32_t state = k * 1664525u + 1013904223u;
    state ^= state >> 15;
    state *= 2246822519u;
    state ^= state >> 13;
    float noise = (float)((int32_t)(state >> 8) - (1 << 23)) * (0.02f / 8388608.0f);
    *i_a = ((k / 125u) % 2u ? 0.3f : -0.3f) + noise;
    if (k == 700u) {
        uint32_t nan_bits = 0x7fc00000u;
        memcpy(x_a, &nan_bits, sizeof *x_a);
    }
    if (k == 800u) *x_a = 1e3f;
}

static inline char *golden_put_text(char *p, const char *text) {
    while (*text) *p++ = *text++;
    return p;
}

static inline char *golden_put_hex(char *p, uint32_t value) {
    static const char digits[] = "0123456789abcdef";
    for (int shift = 28; shift >= 0; shift -= 4) *p++ = digits[(value >> shift) & 0xFu];
    return p;
}

static inline char *golden_put_u32(char *p, uint32_t value) {
    char tmp[10];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + value % 10u);
        value /= 10u;
    } while (value != 0u);
    while (n > 0) *p++ = tmp[--n];
    return p;
}

/* FNV-1a over 32-bit words. */
static inline uint32_t golden_hash(uint32_t hash, uint32_t word) {
    for (int b = 0; b < 4; b++) {
        hash ^= (word >> (8 * b)) & 0xFFu;
        hash *= 16777619u;
    }
    return hash;
}

/* Configures the design, runs GOLDEN_STEPS samples and emits the text to compare; returns
 * 0, or 1 if the API misbehaved (then the text says what). */
static inline int golden_run(int32_t (*init)(void), golden_emit_t emit) {
    char line[160];
    char *p;
    int32_t code = init();
    if (code != ARSO_OK) {
        p = golden_put_text(line, "FAIL: design init returned -");
        p = golden_put_u32(p, (uint32_t)(-code));
        golden_put_text(p, "\n")[0] = '\0';
        emit(line);
        return 1;
    }
    float x[ARSO_NX];
    uint32_t hash = 2166136261u, statuses[5] = {0};
    for (uint32_t k = 0; k < GOLDEN_STEPS; k++) {
        float x_a, i_a;
        golden_sample(k, &x_a, &i_a);
        int32_t status = arso_step(x_a, i_a, x);
        if (status < 1 || status > 4) {
            emit("FAIL: arso_step returned an error\n");
            return 1;
        }
        statuses[status]++;
        hash = golden_hash(hash, (uint32_t)status);
        for (int j = 0; j < ARSO_NX; j++) {
            uint32_t bits;
            memcpy(&bits, &x[j], sizeof bits);
            hash = golden_hash(hash, bits);
        }
    }
    p = golden_put_text(line, "states ");
    p = golden_put_u32(p, (uint32_t)ARSO_NX);
    p = golden_put_text(p, ", steps ");
    p = golden_put_u32(p, GOLDEN_STEPS);
    p = golden_put_text(p, ": accepted ");
    p = golden_put_u32(p, statuses[1]);
    p = golden_put_text(p, ", clamped ");
    p = golden_put_u32(p, statuses[2]);
    p = golden_put_text(p, ", rejected ");
    p = golden_put_u32(p, statuses[3] + statuses[4]);
    p = golden_put_text(p, " (counters ");
    p = golden_put_u32(p, arso_clamped());
    p = golden_put_text(p, ", ");
    p = golden_put_u32(p, arso_rejected());
    p = golden_put_text(p, "), hash of every x_hat bit ");
    p = golden_put_hex(p, hash);
    golden_put_text(p, "\n")[0] = '\0';
    emit(line);
    for (int j = 0; j < ARSO_NX; j++) {
        uint32_t bits;
        memcpy(&bits, &x[j], sizeof bits);
        p = golden_put_text(line, "x_hat[");
        p = golden_put_u32(p, (uint32_t)j);
        p = golden_put_text(p, "] bits ");
        p = golden_put_hex(p, bits);
        golden_put_text(p, "\n")[0] = '\0';
        emit(line);
    }
    float v, d, f;
    if (arso_signals(&v, &d, &f) != ARSO_OK) {
        emit("FAIL: arso_signals\n");
        return 1;
    }
    const float signals[3] = {v, d, f};
    for (int j = 0; j < 3; j++) {
        uint32_t bits;
        memcpy(&bits, &signals[j], sizeof bits);
        p = golden_put_text(line, j == 0 ? "velocity bits " : (j == 1 ? "disturbance bits " : "reaction force bits "));
        p = golden_put_hex(p, bits);
        golden_put_text(p, "\n")[0] = '\0';
        emit(line);
    }
    return 0;
}

#endif /* GOLDEN_RUN_H */
