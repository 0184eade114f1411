/*
 * Host test of the firmware example: links libarso_firmware.a through include/arso.h.
 *
 *   cc -std=c11 -Wall -Wextra -Werror -pedantic -DARSO_TEST_STABILITY_CHECK=0 -Iexamples/firmware/include \
 *      examples/firmware/c/test_firmware.c examples/firmware/target/release/libarso_firmware.a -lm
 *
 * (`make firmware` builds the library and runs this both ways.) Checks the error codes, the
 * row-major matrix layout (against an open-loop reference computed here), the rejection of
 * NaN/infinite samples and of samples that would overflow the state, with the state left
 * exactly as it was, the re-priming after a run of the latter, clamping, the intermediate
 * signals, reset and the state-feedback functions, and (on Linux) ARSO_ERR_BUSY from a call
 * made while another holds the estimator. Exits non-zero on any failure.
 *
 * Build with -DARSO_TEST_STABILITY_CHECK=1 against a library built with the cargo feature
 * `stability-check` (ARSO_INIT_REQUIRE_STABLE then refuses unstable designs), or with 0
 * (the default build, which refuses the flag itself with ARSO_ERR_UNSUPPORTED).
 */
#if defined(__linux__)
/* sigaction, siginfo_t, mmap and mprotect for the ARSO_ERR_BUSY test. */
#define _DEFAULT_SOURCE
#endif
#include <math.h>
#include <stdio.h>
#include <string.h>

#if defined(__linux__)
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

#include "arso.h"

static int passed = 0;
static int failed = 0;

#define CHECK(cond)                                                                                                    \
    do {                                                                                                               \
        if (cond) {                                                                                                    \
            passed++;                                                                                                  \
        } else {                                                                                                       \
            failed++;                                                                                                  \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);                                   \
        }                                                                                                              \
    } while (0)

#ifndef ARSO_TEST_STABILITY_CHECK
#error "define ARSO_TEST_STABILITY_CHECK to 1 or 0: was the library built with --features stability-check?"
#endif

#define NX ARSO_NX
#define NU ARSO_NU
#define TS 1e-3f
#define PI 3.14159265358979f

/* Row-major matrices of a simple valid design. */
static float phi[NX * NX];
static float gamma0[NX * NU];
static float gamma1[NX * NU];
static float c_row[NX];
static float d_row[NU];
static float k_open[NX];   /* zero gain: open loop */
static float k_closed[NX]; /* small gain: closed loop */

static const arso_dob_params_t dob = {0.059f, 6.43f, 628.0f, TS, 2};
static const arso_rfob_params_t rfob = {628.0f, TS, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};

static void make_design(void) {
    memset(phi, 0, sizeof phi);
    /* Block-diagonal rotation-and-decay 2x2 blocks (spectral radius 0.99) ... */
    for (int b = 0; b < NX / 2; b++) {
        float r = 0.99f, th = 0.05f * (float)(b + 1);
        int i = 2 * b;
        phi[i * NX + i] = r * cosf(th);
        phi[i * NX + i + 1] = r * sinf(th);
        phi[(i + 1) * NX + i] = -r * sinf(th);
        phi[(i + 1) * NX + i + 1] = r * cosf(th);
    }
    /* ... and a strictly upper coupling (row 0, column 2), so a transposed read shows. */
    phi[0 * NX + 2] = 0.05f;
    /* Inputs: x_a (column 0) through both hold terms, i_a (column 2) through gamma0. Column 1
     * (the DOB's velocity) is left out so the open-loop reference below needs no DOB. */
    for (int r = 0; r < NX; r++) {
        gamma0[r * NU + 0] = 0.01f * (float)(r + 1);
        gamma0[r * NU + 1] = 0.0f;
        gamma0[r * NU + 2] = 0.002f * (float)(NX - r);
        gamma1[r * NU + 0] = 0.005f * (float)(r % 3);
        gamma1[r * NU + 1] = 0.0f;
        gamma1[r * NU + 2] = 0.0f;
        c_row[r] = (r == 0) ? 1.0f : (r == 2 ? 0.5f : 0.0f);
        k_open[r] = 0.0f;
        k_closed[r] = (r < 4) ? 0.01f : 0.0f;
    }
    d_row[0] = 0.0f;
    d_row[1] = 0.0f;
    d_row[2] = 0.0f;
}

static float x_a_at(int k) { return 1e-3f * sinf(2.0f * PI * 5.0f * (float)k * TS); }
static float i_a_at(int k) { return 0.05f * sinf(2.0f * PI * 3.0f * (float)k * TS + 0.3f); }

static int init_closed(const arso_bounds_t *bounds) {
    return arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, ARSO_FORM_CURRENT, &dob, &rfob, bounds, 0);
}

static int all_finite(const float *x) {
    for (int i = 0; i < NX; i++) {
        if (!isfinite(x[i])) return 0;
    }
    return 1;
}

static void test_before_init(void) {
    float x[NX];
    CHECK(arso_step(0.0f, 0.0f, x) == ARSO_ERR_NOT_INITIALISED);
    CHECK(arso_rejected() == 0);
    CHECK(arso_reset() == ARSO_ERR_NOT_INITIALISED);
    float v, d, f;
    CHECK(arso_signals(&v, &d, &f) == ARSO_ERR_NOT_INITIALISED);
    CHECK(arso_footprint() > sizeof(float) * NX * NX);
    CHECK(arso_nx() == NX);
}

static void test_init_errors(void) {
    arso_dob_params_t bad_dob = dob;
    arso_rfob_params_t bad_rfob = rfob;
    arso_bounds_t bad_bounds = {0.1f, -0.1f, -1.0f, 1.0f};

    CHECK(arso_init(NULL, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &rfob, NULL, 0) == ARSO_ERR_NULL);
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, NULL, 1, &dob, &rfob, NULL, 0) == ARSO_ERR_NULL);
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, NULL, &rfob, NULL, 0) == ARSO_ERR_NULL);
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 2, &dob, &rfob, NULL, 0) == ARSO_ERR_INVALID_ARGUMENT);

    float saved = phi[5 * NX + 3];
    phi[5 * NX + 3] = NAN;
    CHECK(init_closed(NULL) == ARSO_ERR_NON_FINITE);
    phi[5 * NX + 3] = saved;

    bad_dob.mass = -0.059f;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &bad_dob, &rfob, NULL, 0) == ARSO_ERR_NOT_POSITIVE);
    bad_dob = dob;
    bad_dob.force_constant = 0.0f;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &bad_dob, &rfob, NULL, 0) == ARSO_ERR_NOT_POSITIVE);
    /* g Ts so small that a gain underflows to zero in f32. */
    bad_dob = dob;
    bad_dob.bandwidth = 1e-30f;
    bad_dob.sample_time = 1e-20f;
    bad_rfob.bandwidth = 1e-30f;
    bad_rfob.sample_time = 1e-20f;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &bad_dob, &bad_rfob, NULL, 0) ==
          ARSO_ERR_INVALID_ARGUMENT);
    bad_rfob = rfob;
    bad_dob = dob;
    bad_dob.order = 4;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &bad_dob, &rfob, NULL, 0) ==
          ARSO_ERR_INVALID_ARGUMENT);
    bad_rfob.viscous = -1.0f;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &bad_rfob, NULL, 0) == ARSO_ERR_NEGATIVE);
    CHECK(init_closed(&bad_bounds) == ARSO_ERR_INVALID_BOUNDS);
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &rfob, NULL, 2u) ==
          ARSO_ERR_INVALID_ARGUMENT);

    /* The DOB and the RFOB run at one sample time. */
    bad_dob = dob;
    bad_dob.sample_time = 10.0f * TS;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &bad_dob, &rfob, NULL, 0) ==
          ARSO_ERR_SAMPLE_TIME_MISMATCH);

    /* An unstable error matrix: refused only when asked (phi scaled past the unit circle). */
    float unstable_phi[NX * NX];
    for (int i = 0; i < NX * NX; i++) unstable_phi[i] = 1.5f * phi[i];
#if ARSO_TEST_STABILITY_CHECK
    CHECK(arso_init(unstable_phi, gamma0, gamma1, c_row, d_row, k_open, 1, &dob, &rfob, NULL,
                    ARSO_INIT_REQUIRE_STABLE) == ARSO_ERR_UNSTABLE);
#else
    /* Without the feature the flag itself is refused, whatever the design. */
    CHECK(arso_init(unstable_phi, gamma0, gamma1, c_row, d_row, k_open, 1, &dob, &rfob, NULL,
                    ARSO_INIT_REQUIRE_STABLE) == ARSO_ERR_UNSUPPORTED);
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &rfob, NULL, ARSO_INIT_REQUIRE_STABLE) ==
          ARSO_ERR_UNSUPPORTED);
#endif
    CHECK(arso_set_bounds(&bad_bounds) == ARSO_ERR_INVALID_BOUNDS);
    CHECK(arso_set_bounds(NULL) == ARSO_ERR_NULL);
    arso_bounds_t ok_bounds = {-1.0f, 1.0f, -1.0f, 1.0f};
    CHECK(arso_set_bounds(&ok_bounds) == ARSO_ERR_NOT_INITIALISED);

    /* None of the failures configured anything. */
    float x[NX];
    CHECK(arso_step(0.0f, 0.0f, x) == ARSO_ERR_NOT_INITIALISED);
}

/* K = 0: the estimate is the model alone, x[k+1] = phi x + gamma0 u[k] + gamma1 u[k+1], which
 * this file computes itself (in double) from the same row-major arrays. */
static void test_open_loop_layout(void) {
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_open, ARSO_FORM_CURRENT, &dob, &rfob, NULL, 0) == ARSO_OK);
    double xi[NX] = {0};
    double worst = 0.0, scale = 0.0;
    for (int k = 0; k < 500; k++) {
        float x_a = x_a_at(k), i_a = i_a_at(k);
        double u[NU] = {x_a, 0.0, i_a};
        double x_ref[NX];
        for (int r = 0; r < NX; r++) {
            double g1u = 0.0;
            for (int j = 0; j < NU; j++) g1u += (double)gamma1[r * NU + j] * u[j];
            x_ref[r] = (k == 0) ? 0.0 : xi[r] + g1u; /* first sample: the initial estimate */
        }
        for (int r = 0; r < NX; r++) {
            double acc = 0.0;
            for (int j = 0; j < NX; j++) acc += (double)phi[r * NX + j] * x_ref[j];
            for (int j = 0; j < NU; j++) acc += (double)gamma0[r * NU + j] * u[j];
            xi[r] = acc;
        }
        float x[NX];
        int status = arso_step(x_a, i_a, x);
        CHECK(status == ARSO_STATUS_ACCEPTED);
        for (int r = 0; r < NX; r++) {
            double err = fabs((double)x[r] - x_ref[r]);
            if (err > worst) worst = err;
            if (fabs(x_ref[r]) > scale) scale = fabs(x_ref[r]);
        }
    }
    printf("open loop: max |x_hat - reference| = %.3g (reference up to %.3g)\n", worst, scale);
    CHECK(scale > 1e-3);          /* the reference really moved */
    CHECK(worst <= 1e-5 * scale); /* f32 rounding only: a layout error would be O(scale) */
}

/* Runs `n` steps from sample `first`; returns the last status, writes the last estimate. */
static int run(int first, int n, float *x) {
    int status = 0;
    for (int k = first; k < first + n; k++) {
        status = arso_step(x_a_at(k), i_a_at(k), x);
        if (status != ARSO_STATUS_ACCEPTED) return status;
    }
    return status;
}

static void test_rejection(void) {
    float x[NX], before[NX], after[NX], reference[NX];

    /* Reference: 1500 clean samples. */
    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 1500, reference) == ARSO_STATUS_ACCEPTED);
    CHECK(all_finite(reference));

    /* Same samples with a NaN encoder reading and an infinite current after the first 1000. */
    CHECK(init_closed(NULL) == ARSO_OK); /* re-init starts from zero and resets the counters */
    CHECK(arso_rejected() == 0);
    CHECK(run(0, 1000, before) == ARSO_STATUS_ACCEPTED);
    float v0, d0, f0, v1, d1, f1;
    CHECK(arso_signals(&v0, &d0, &f0) == ARSO_OK);
    CHECK(isfinite(v0) && isfinite(d0) && isfinite(f0));

    CHECK(arso_step(NAN, i_a_at(1000), x) == ARSO_STATUS_REJECTED_INPUT);
    CHECK(memcmp(x, before, sizeof x) == 0); /* the last estimate is returned */
    CHECK(arso_rejected() == 1);
    CHECK(arso_step(x_a_at(1000), INFINITY, x) == ARSO_STATUS_REJECTED_INPUT);
    CHECK(memcmp(x, before, sizeof x) == 0);
    CHECK(arso_rejected() == 2);
    CHECK(arso_signals(&v1, &d1, &f1) == ARSO_OK);
    CHECK(v0 == v1 && d0 == d1 && f0 == f1);

    /* The rejected samples changed nothing: continuing gives bit for bit the reference. */
    CHECK(run(1000, 500, after) == ARSO_STATUS_ACCEPTED);
    CHECK(memcmp(after, reference, sizeof after) == 0);
    CHECK(arso_rejected() == 2);

    /* A failed re-init keeps the running estimator. */
    CHECK(arso_init(NULL, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &rfob, NULL, 0) == ARSO_ERR_NULL);
    CHECK(arso_rejected() == 2);
    CHECK(arso_step(x_a_at(1500), i_a_at(1500), x) == ARSO_STATUS_ACCEPTED);

    CHECK(arso_step(x_a_at(1501), i_a_at(1501), NULL) == ARSO_ERR_NULL);

    CHECK(arso_reset() == ARSO_OK);
    CHECK(arso_rejected() == 0);
    CHECK(run(0, 1500, after) == ARSO_STATUS_ACCEPTED);
    CHECK(memcmp(after, reference, sizeof after) == 0); /* reset is a fresh start */
}

/* A refused reconfiguration leaves the running estimator exactly as it was: the steps after
 * it equal, bit for bit, those of a run that never saw it. */
static void test_refused_reconfiguration_keeps_the_estimator(void) {
    float want[NX], got[NX];
    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 100, want) == ARSO_STATUS_ACCEPTED);

    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 50, got) == ARSO_STATUS_ACCEPTED);
    float saved = k_closed[NX - 1];
    k_closed[NX - 1] = INFINITY; /* the last entry of the last matrix read */
    CHECK(init_closed(NULL) == ARSO_ERR_NON_FINITE);
    k_closed[NX - 1] = saved;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, NULL, k_closed, 1, &dob, &rfob, NULL, 0) == ARSO_ERR_NULL);
    arso_dob_params_t slower = dob;
    slower.sample_time = 2.0f * TS;
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &slower, &rfob, NULL, 0) ==
          ARSO_ERR_SAMPLE_TIME_MISMATCH);
    float unstable_phi[NX * NX];
    for (int i = 0; i < NX * NX; i++) unstable_phi[i] = 1.5f * phi[i];
    CHECK(arso_init(unstable_phi, gamma0, gamma1, c_row, d_row, k_open, 1, &dob, &rfob, NULL,
                    ARSO_INIT_REQUIRE_STABLE) == (ARSO_TEST_STABILITY_CHECK ? ARSO_ERR_UNSTABLE : ARSO_ERR_UNSUPPORTED));
    CHECK(run(50, 50, got) == ARSO_STATUS_ACCEPTED);
    CHECK(memcmp(want, got, sizeof want) == 0);
}

/* Consecutive status-4 samples that re-prime the estimator (arso.h, ARSO_STATUS_REJECTED_STATE). */
#define RECOVERY_AFTER 10

/* Absurd but finite samples that would overflow the state: status 4, state unchanged and
 * counted; fewer than RECOVERY_AFTER in a row are samples that never happened, the
 * RECOVERY_AFTER-th re-primes the estimator (the next sample starts it afresh). */
static void test_rejected_state_and_recovery(void) {
    float x[NX], before[NX], reference[NX], got[NX];
    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 300, reference) == ARSO_STATUS_ACCEPTED);

    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 200, before) == ARSO_STATUS_ACCEPTED);
    for (int n = 1; n < RECOVERY_AFTER; n++) {
        CHECK(arso_step(3e38f, 0.0f, x) == ARSO_STATUS_REJECTED_STATE);
        CHECK(memcmp(x, before, sizeof x) == 0); /* the last estimate is returned */
        CHECK(arso_rejected() == (uint32_t)n);
    }
    CHECK(run(200, 100, got) == ARSO_STATUS_ACCEPTED);
    CHECK(memcmp(got, reference, sizeof got) == 0); /* as if they never happened */

    /* The RECOVERY_AFTER-th in a row re-primes: from the next sample on, the same
     * estimates as after arso_reset (only the counters are kept). */
    for (int n = 1; n <= RECOVERY_AFTER; n++) {
        CHECK(arso_step(3e38f, 0.0f, x) == ARSO_STATUS_REJECTED_STATE);
    }
    CHECK(memcmp(x, got, sizeof x) == 0); /* held until the next sample */
    CHECK(arso_rejected() == 2 * RECOVERY_AFTER - 1);
    CHECK(run(300, 50, got) == ARSO_STATUS_ACCEPTED);
    CHECK(arso_rejected() == 2 * RECOVERY_AFTER - 1);
    CHECK(arso_reset() == ARSO_OK);
    CHECK(run(300, 50, x) == ARSO_STATUS_ACCEPTED);
    CHECK(memcmp(got, x, sizeof x) == 0);
}

/* Misaligned pointers are refused with ARSO_ERR_INVALID_ARGUMENT and change nothing (the
 * pointer is only formed and passed here; the library checks it before any access). */
static void test_misaligned(void) {
    static union {
        float f[NX * NX + 1];
        unsigned char b[sizeof(float) * (NX * NX + 1)];
    } buf;
    float *odd = (float *)(void *)(buf.b + 1);
    float x[NX], before[NX], d, f;
    memcpy(buf.b + 1, phi, sizeof phi);
    CHECK(arso_init(odd, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &rfob, NULL, 0) == ARSO_ERR_INVALID_ARGUMENT);
    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 100, before) == ARSO_STATUS_ACCEPTED);
    CHECK(arso_step(x_a_at(100), i_a_at(100), odd) == ARSO_ERR_INVALID_ARGUMENT);
    CHECK(arso_signals(odd, &d, &f) == ARSO_ERR_INVALID_ARGUMENT);
    CHECK(arso_set_bounds((const arso_bounds_t *)(const void *)(buf.b + 1)) == ARSO_ERR_INVALID_ARGUMENT);
    CHECK(arso_control_step(x_a_at(100), 0.0f, odd, NULL) == ARSO_ERR_INVALID_ARGUMENT);
    CHECK(arso_feedback_init(odd, k_closed, 0.0f, 0.0f, NULL) == ARSO_ERR_INVALID_ARGUMENT);
    /* Nothing changed: the next sample continues the run. */
    float reference[NX];
    CHECK(run(100, 1, x) == ARSO_STATUS_ACCEPTED);
    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(run(0, 101, reference) == ARSO_STATUS_ACCEPTED);
    CHECK(memcmp(x, reference, sizeof x) == 0);
}

static void test_bounds(void) {
    arso_bounds_t bounds = {-2e-3f, 2e-3f, -1.0f, 1.0f};
    float x[NX];
    CHECK(init_closed(&bounds) == ARSO_OK);
    CHECK(run(0, 100, x) == ARSO_STATUS_ACCEPTED);
    CHECK(arso_step(5e-3f, 0.0f, x) == ARSO_STATUS_CLAMPED);
    CHECK(arso_step(0.0f, -3.0f, x) == ARSO_STATUS_CLAMPED);
    CHECK(arso_clamped() == 2);
    CHECK(arso_rejected() == 0);
    CHECK(all_finite(x));

#if ARSO_TEST_STABILITY_CHECK
    /* The stable design passes the optional check. */
    CHECK(arso_init(phi, gamma0, gamma1, c_row, d_row, k_closed, 1, &dob, &rfob, NULL, ARSO_INIT_REQUIRE_STABLE) ==
          ARSO_OK);
#else
    CHECK(init_closed(NULL) == ARSO_OK);
#endif
    CHECK(arso_step(5e-3f, 0.0f, x) == ARSO_STATUS_ACCEPTED); /* no bounds yet */
    /* Bounds set on the running estimator: state and counters kept, samples now clamped. */
    float v0, d0, f0, v1, d1, f1;
    CHECK(arso_signals(&v0, &d0, &f0) == ARSO_OK);
    CHECK(arso_set_bounds(&bounds) == ARSO_OK);
    CHECK(arso_signals(&v1, &d1, &f1) == ARSO_OK);
    CHECK(v0 == v1 && d0 == d1 && f0 == f1);
    CHECK(arso_step(5e-3f, 0.0f, x) == ARSO_STATUS_CLAMPED);
    CHECK(arso_clamped() == 1);
    /* A tighter position range now clamps what the first one let through. */
    arso_bounds_t tighter = {-1e-3f, 1e-3f, -1.0f, 1.0f};
    CHECK(arso_step(1.5e-3f, 0.0f, x) == ARSO_STATUS_ACCEPTED);
    CHECK(arso_set_bounds(&tighter) == ARSO_OK);
    CHECK(arso_step(1.5e-3f, 0.0f, x) == ARSO_STATUS_CLAMPED);
    CHECK(arso_clamped() == 2);
}

static void test_feedback(void) {
    float act[2] = {20.0f, 0.5f};
    float gain[NX];
    for (int r = 0; r < NX; r++) gain[r] = 0.5f * (float)(r + 1) - 1.2f;
    float limit = 0.2f, zero = 0.0f, i_now = -1.0f, x[NX];
    const float ref_gain = 60.0f, delay_gain = 0.25f;

    /* Before the law: the combined step refuses; bad laws are refused with their code. */
    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_ERR_NO_FEEDBACK);
    CHECK(arso_feedback_integral(gain, 1.0f, 1e-3f, NULL) == ARSO_ERR_NO_FEEDBACK);
    CHECK(arso_feedback_init(NULL, gain, ref_gain, delay_gain, NULL) == ARSO_ERR_NULL);
    CHECK(arso_feedback_init(act, NULL, ref_gain, delay_gain, NULL) == ARSO_ERR_NULL);
    CHECK(arso_feedback_init(act, gain, NAN, delay_gain, NULL) == ARSO_ERR_NON_FINITE);
    CHECK(arso_feedback_init(act, gain, ref_gain, INFINITY, NULL) == ARSO_ERR_NON_FINITE);
    CHECK(arso_feedback_init(act, gain, ref_gain, delay_gain, &zero) == ARSO_ERR_NOT_POSITIVE);
    float saved = gain[NX - 1];
    gain[NX - 1] = NAN;
    CHECK(arso_feedback_init(act, gain, ref_gain, delay_gain, NULL) == ARSO_ERR_NON_FINITE);
    gain[NX - 1] = saved;
    CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_ERR_NO_FEEDBACK); /* none configured */

    CHECK(arso_feedback_init(act, gain, ref_gain, delay_gain, &limit) == ARSO_OK);
    CHECK(arso_control_step(0.0f, 0.0f, NULL, x) == ARSO_ERR_NULL);

    /* The delay: the current of call k is the law on call k-1's estimate, signals and
     * current (x_hat_out NULL on every third call: the step must not depend on it). */
    double expected = 0.0;
    int saturated = 0, inside = 0;
    for (int k = 0; k < 400; k++) {
        float xa = x_a_at(k), r = (k < 200) ? 2e-3f : -1e-3f, v, d, f;
        float *out = (k % 3 == 2) ? NULL : x;
        if (out == NULL) CHECK(arso_control_step(xa, r, &i_now, NULL) == ARSO_STATUS_ACCEPTED);
        else CHECK(arso_control_step(xa, r, &i_now, x) == ARSO_STATUS_ACCEPTED);
        CHECK(fabs((double)i_now - expected) <= 1e-5 * (1.0 + fabs(expected)));
        if (out == NULL) {
            /* No estimate this call: the next current is not predicted; take it as given. */
            float next;
            CHECK(arso_control_step(x_a_at(k + 1), r, &next, x) == ARSO_STATUS_ACCEPTED);
            k++;
            xa = x_a_at(k);
            i_now = next;
        }
        CHECK(arso_signals(&v, &d, &f) == ARSO_OK);
        double u = ref_gain * (double)r - act[0] * (double)xa - act[1] * (double)v - delay_gain * (double)i_now;
        for (int j = 0; j < NX; j++) u -= (double)gain[j] * (double)x[j];
        if (u > limit) {
            u = limit;
            saturated++;
        } else if (u < -limit) {
            u = -limit;
            saturated++;
        } else {
            inside++;
        }
        expected = u;
    }
    printf("feedback: %d saturated and %d unsaturated commands checked\n", saturated, inside);
    CHECK(saturated > 0 && inside > 0); /* both branches of the law were exercised */

    /* A rejected sample holds the command; reset clears it (the law stays). */
    CHECK(arso_control_step(NAN, 0.0f, &i_now, x) == ARSO_STATUS_REJECTED_INPUT);
    CHECK(fabs((double)i_now - expected) <= 1e-5 * (1.0 + fabs(expected)));
    float held = i_now;
    CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_STATUS_ACCEPTED);
    CHECK(i_now == held); /* the held command, bit for bit */
    CHECK(arso_reset() == ARSO_OK);
    CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_STATUS_ACCEPTED);
    CHECK(i_now == 0.0f);
    /* A failed reconfiguration keeps the law. */
    CHECK(arso_feedback_init(act, gain, ref_gain, delay_gain, &zero) == ARSO_ERR_NOT_POSITIVE);
    CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_STATUS_ACCEPTED);
}

/* Integral action: error codes, then z[k+1] = z[k] + Ts (r - x_hat[NX-2]) and its clamp
 * against a double-precision prediction (zero gains on the estimate: the command is K_i z). */
static void test_feedback_integral(void) {
    float act[2] = {0.0f, 0.0f}, gain[NX], out[NX], x[NX], i_now;
    for (int r = 0; r < NX; r++) {
        gain[r] = 0.0f;
        out[r] = (r == NX - 2) ? 1.0f : 0.0f;
    }
    float limit = 1.0f, clamp = 0.5f, zero = 0.0f;
    const float ki = 1e5f, ts = 1e-3f, r = 2e-3f;
    CHECK(arso_feedback_init(act, gain, 0.0f, 0.0f, &limit) == ARSO_OK);
    CHECK(arso_feedback_integral(NULL, ki, ts, NULL) == ARSO_ERR_NULL);
    CHECK(arso_feedback_integral(out, NAN, ts, NULL) == ARSO_ERR_NON_FINITE);
    CHECK(arso_feedback_integral(out, ki, 0.0f, NULL) == ARSO_ERR_NOT_POSITIVE);
    CHECK(arso_feedback_integral(out, ki, ts, &zero) == ARSO_ERR_NOT_POSITIVE);
    CHECK(arso_feedback_integral(out, ki, ts, &clamp) == ARSO_OK);
    CHECK(arso_reset() == ARSO_OK);
    double z = 0.0, expected = 0.0;
    int clamped = 0;
    for (int k = 0; k < 50; k++) {
        CHECK(arso_control_step(0.0f, r, &i_now, x) == ARSO_STATUS_ACCEPTED);
        CHECK(fabs((double)i_now - expected) <= 1e-5 * (1.0 + fabs(expected)));
        expected = (double)ki * z; /* this call's command uses z before its update */
        z += (double)ts * ((double)r - (double)x[NX - 2]);
        if (fabs((double)ki * z) > (double)clamp) {
            z = copysign((double)clamp / (double)ki, z);
            clamped++;
        }
    }
    CHECK(clamped > 0 && clamped < 50); /* integrated, then clamped */
    /* arso_feedback_init removes the integral action again. */
    CHECK(arso_feedback_init(act, gain, 0.0f, 0.0f, &limit) == ARSO_OK);
    CHECK(arso_control_step(0.0f, r, &i_now, x) == ARSO_STATUS_ACCEPTED);
    CHECK(arso_control_step(0.0f, r, &i_now, x) == ARSO_STATUS_ACCEPTED);
    CHECK(i_now == 0.0f);
}

/* The law after the estimator: a sample the estimator rejects for its state holds the
 * command (the reading is finite, so the law alone would not hold it), and in a clamped
 * sample the law sees the reading clamped, as the estimator did. */
static void test_feedback_after_the_estimator(void) {
    float act[2] = {100.0f, 0.0f}, gain[NX], x[NX], i_now = -1.0f, limit = 2.0f;
    for (int r = 0; r < NX; r++) gain[r] = 0.0f;
    arso_bounds_t bounds = {-1e-3f, 1e-3f, -5.0f, 5.0f};

    CHECK(init_closed(NULL) == ARSO_OK);
    CHECK(arso_feedback_init(act, gain, 0.0f, 0.0f, &limit) == ARSO_OK);
    for (int k = 0; k < 20; k++) CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_STATUS_ACCEPTED);
    CHECK(i_now == 0.0f);
    /* 1e35 m overflows the DOB's state (status 4); -100 A/m * 1e35 m would be clipped to -2 A. */
    CHECK(arso_control_step(1e35f, 0.0f, &i_now, x) == ARSO_STATUS_REJECTED_STATE);
    CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_STATUS_ACCEPTED);
    CHECK(i_now == 0.0f); /* held */

    /* The same history twice, with 2 mm (clamped to 1 mm) and with 1 mm: the same command. */
    float command[2];
    const float reading[2] = {2e-3f, 1e-3f};
    const int status[2] = {ARSO_STATUS_CLAMPED, ARSO_STATUS_ACCEPTED};
    for (int run = 0; run < 2; run++) {
        CHECK(init_closed(&bounds) == ARSO_OK);
        CHECK(arso_feedback_init(act, gain, 0.0f, 0.0f, &limit) == ARSO_OK);
        for (int k = 0; k < 20; k++) CHECK(arso_control_step(0.0f, 0.0f, &i_now, x) == ARSO_STATUS_ACCEPTED);
        CHECK(arso_control_step(reading[run], 0.0f, &i_now, x) == status[run]);
        CHECK(arso_control_step(0.0f, 0.0f, &command[run], x) == ARSO_STATUS_ACCEPTED);
    }
    CHECK(command[0] == command[1]);                                        /* bit for bit */
    CHECK(fabs((double)command[1] + 0.1) < 0.05); /* about -100 A/m * 1 mm: the law did act */
}

#if defined(__linux__)
/* ARSO_ERR_BUSY, as arso.h documents it: a call from an interrupt that preempted another
 * call. The "interrupt" here is a SIGSEGV raised inside the library while it holds the
 * estimator, at a point the test chooses: the memory the interrupted call reads (arso_init's
 * phi) or writes (arso_step's x_hat_out) is on a page without that access. The handler makes
 * every call of the C API, each of which must return ARSO_ERR_BUSY (the counters 0) and
 * change nothing, then gives the page its access back and returns, and the interrupted
 * call finishes. */
enum busy_scene { SCENE_NONE, SCENE_STEP, SCENE_INIT };
static volatile enum busy_scene scene = SCENE_NONE;
static char *page;
static size_t page_size;
static volatile int faults;
/* What the calls from the handler returned, and their output buffers (left untouched). */
static int32_t in_handler[9];
static uint32_t counters_in_handler[2];
static float handler_x[NX], handler_signals[3], handler_current;

static void on_fault(int sig, siginfo_t *info, void *context) {
    (void)sig;
    (void)context;
    char *addr = (char *)info->si_addr;
    if (scene == SCENE_NONE || addr < page || addr >= page + page_size) {
        signal(SIGSEGV, SIG_DFL); /* a real fault: crash on the retried access */
        return;
    }
    faults++;
    float act[2] = {1.0f, 0.0f}, gain[NX] = {0}, one_hot[NX] = {0};
    const arso_bounds_t bounds = {-1.0f, 1.0f, -1.0f, 1.0f};
    in_handler[0] = arso_step(1e-3f, 0.1f, handler_x);
    in_handler[1] = arso_control_step(1e-3f, 0.0f, &handler_current, handler_x);
    in_handler[2] = init_closed(NULL);
    in_handler[3] = arso_set_bounds(&bounds);
    in_handler[4] = arso_signals(&handler_signals[0], &handler_signals[1], &handler_signals[2]);
    in_handler[5] = arso_reset();
    in_handler[6] = arso_feedback_init(act, gain, 0.0f, 0.0f, NULL);
    in_handler[7] = arso_feedback_integral(one_hot, 1.0f, TS, NULL);
    in_handler[8] = (int32_t)arso_nx(); /* needs no estimator: answers */
    counters_in_handler[0] = arso_rejected();
    counters_in_handler[1] = arso_clamped();
    mprotect(page, page_size, PROT_READ | PROT_WRITE);
}

static void check_every_call_was_busy(void) {
    for (int i = 0; i < 8; i++) CHECK(in_handler[i] == ARSO_ERR_BUSY);
    CHECK(in_handler[8] == NX);
    CHECK(counters_in_handler[0] == 0 && counters_in_handler[1] == 0); /* "0 while busy": not counts */
    for (int i = 0; i < NX; i++) CHECK(handler_x[i] == -7.0f);       /* nothing written */
    CHECK(handler_signals[0] == -7.0f && handler_signals[1] == -7.0f && handler_signals[2] == -7.0f);
    CHECK(handler_current == -7.0f);
}

static void reset_handler_outputs(void) {
    for (int i = 0; i < 9; i++) in_handler[i] = 12345;
    for (int i = 0; i < NX; i++) handler_x[i] = -7.0f;
    handler_signals[0] = handler_signals[1] = handler_signals[2] = handler_current = -7.0f;
    counters_in_handler[0] = counters_in_handler[1] = 99;
    faults = 0;
}

static void test_busy(void) {
    page_size = (size_t)sysconf(_SC_PAGESIZE);
    void *mapped = mmap(NULL, page_size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    CHECK(mapped != MAP_FAILED);
    if (mapped == MAP_FAILED) return;
    page = mapped;
    struct sigaction action, previous;
    memset(&action, 0, sizeof action);
    action.sa_sigaction = on_fault;
    action.sa_flags = SA_SIGINFO;
    sigemptyset(&action.sa_mask);
    CHECK(sigaction(SIGSEGV, &action, &previous) == 0);

    /* The reference: 40 clamped and accepted samples, then two more, uninterrupted. */
    const arso_bounds_t bounds = {-5e-4f, 5e-4f, -1.0f, 1.0f};
    float expected[2][NX], x[NX];
    CHECK(init_closed(&bounds) == ARSO_OK);
    for (int k = 0; k < 40; k++) arso_step(x_a_at(k), i_a_at(k), x);
    uint32_t clamped = arso_clamped();
    CHECK(clamped > 0);
    for (int j = 0; j < 2; j++) CHECK(arso_step(x_a_at(40 + j), i_a_at(40 + j), expected[j]) > 0);

    /* arso_step interrupted while it writes the estimate: the calls in the interrupt are
     * refused, the step finishes with the reference's estimate, and the refused reset,
     * bounds and init changed nothing (the next step is the reference's too). */
    float *out = (float *)(void *)page;
    CHECK(init_closed(&bounds) == ARSO_OK);
    for (int k = 0; k < 40; k++) arso_step(x_a_at(k), i_a_at(k), x);
    reset_handler_outputs();
    scene = SCENE_STEP;
    CHECK(mprotect(page, page_size, PROT_READ) == 0);
    int32_t status = arso_step(x_a_at(40), i_a_at(40), out);
    scene = SCENE_NONE;
    CHECK(faults == 1);
    CHECK(status == ARSO_STATUS_ACCEPTED || status == ARSO_STATUS_CLAMPED);
    CHECK(memcmp(out, expected[0], sizeof expected[0]) == 0);
    check_every_call_was_busy();
    CHECK(arso_step(x_a_at(41), i_a_at(41), x) > 0);
    CHECK(memcmp(x, expected[1], sizeof x) == 0);
    CHECK(arso_clamped() >= clamped); /* no reset happened */

    /* arso_init interrupted while it copies phi (the header's case: an arso_step from an
     * interrupt meanwhile): refused, and the init then completes with the new design. */
    float *phi_copy = (float *)(void *)page;
    memcpy(phi_copy, phi, sizeof phi);
    reset_handler_outputs();
    scene = SCENE_INIT;
    CHECK(mprotect(page, page_size, PROT_NONE) == 0);
    status = arso_init(phi_copy, gamma0, gamma1, c_row, d_row, k_closed, ARSO_FORM_CURRENT, &dob, &rfob, &bounds, 0);
    scene = SCENE_NONE;
    CHECK(faults == 1);
    CHECK(status == ARSO_OK);
    check_every_call_was_busy();
    for (int k = 0; k < 40; k++) arso_step(x_a_at(k), i_a_at(k), x);
    for (int j = 0; j < 2; j++) {
        CHECK(arso_step(x_a_at(40 + j), i_a_at(40 + j), x) > 0);
        CHECK(memcmp(x, expected[j], sizeof x) == 0);
    }

    CHECK(sigaction(SIGSEGV, &previous, NULL) == 0);
    munmap(mapped, page_size);
}
#else
/* Elsewhere ARSO_ERR_BUSY needs a real interrupt (the QEMU test image does not provoke it). */
static void test_busy(void) {}
#endif

int main(void) {
    make_design();
    test_before_init();
    test_init_errors();
    test_open_loop_layout();
    test_rejection();
    test_refused_reconfiguration_keeps_the_estimator();
    test_rejected_state_and_recovery();
    test_misaligned();
    test_bounds();
    test_feedback();
    test_feedback_integral();
    test_feedback_after_the_estimator();
    test_busy();
    /* This host's layout: 1168 B on x86-64 against 920 B on the Cortex-M4F (arso.h). */
    printf("static estimator (arso_footprint, this host's layout): %u bytes\n", arso_footprint());
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
