/*
 * arso.h - C interface of the arso firmware example (libarso_firmware.a).
 *
 * One static action-reaction estimator: ARSO_NX states (8 unless the library was built
 * with ARSO_NX=n), single precision, estimating a flexible plant from the actuator's
 * encoder position and motor current only. Configure it once with arso_init() (or the
 * arso_design_init() that arso.to_c generates for a design), then call arso_step() once
 * per sample (e.g. from the control ISR).
 *
 * State feedback on the estimate (optional): configure the law with arso_feedback_init()
 * (or the NAME_init() that arso.feedback_to_c generates), then call arso_control_step()
 * instead of arso_step() once per sample: encoder position and reference in, the current to
 * apply out. That current was computed at the previous sample (the one-sample computation
 * delay the law is designed for, as arso::ControlledEstimator in Rust). Do not mix
 * arso_step() and arso_control_step() on one run: arso_step() does not advance the law.
 *
 * Return codes: negative values are errors; 0 (ARSO_OK) is success for the configuring
 * functions, arso_signals() and arso_reset(); arso_step() and arso_control_step() return
 * the step status 1..4.
 *
 * Concurrency: the estimator is a single static. A call that finds it in use by an
 * interrupted call returns ARSO_ERR_BUSY and does nothing (no undefined behaviour). It is
 * in use only inside another arso_* call (all but arso_nx and arso_footprint take it), so
 * ARSO_ERR_BUSY needs a preempting caller: an interrupt handler (or, on a host, a signal
 * handler or a second thread) that calls while an arso_init, arso_step, ... of the code it
 * interrupted has not returned. A program that calls from one context only never sees it.
 * The host test provokes it from a signal raised inside arso_step and inside arso_init
 * (c/test_firmware.c, test_busy). On cores without compare-and-swap (Cortex-M0/M0+) this
 * guard is sound on a single core only.
 *
 * Units: SI (m, m/s, A, N, kg, s, rad/s).
 */
#ifndef ARSO_H
#define ARSO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Number of estimated states: 8 by default (actuator + 3 masses: [x_a, v_a, x_1, v_1, x_2,
 * v_2, x_3, v_3]; the runtime does not care what the states mean). A library built with
 * ARSO_NX=n in the environment has n states: define ARSO_NX to n before including this
 * header (the arso_design.h that arso.to_c writes does), and check arso_nx() at start-up. */
#ifndef ARSO_NX
#define ARSO_NX 8
#endif
/* Number of observer inputs: u = [x_a, v_hat_a, i_a]. */
#define ARSO_NU 3

/* Success (arso_init, arso_set_bounds, arso_signals, arso_reset, arso_feedback_init,
 * arso_feedback_integral). */
#define ARSO_OK 0
/* arso_step statuses. */
#define ARSO_STATUS_ACCEPTED 1       /* sample used as given */
#define ARSO_STATUS_CLAMPED 2        /* sample outside the bounds, clamped, then used */
#define ARSO_STATUS_REJECTED_INPUT 3 /* x_a or i_a NaN/infinite: state unchanged, counted */
#define ARSO_STATUS_REJECTED_STATE 4 /* would have made the state non-finite: unchanged, counted;
                                      * the 10th in a row re-primes the estimator (see arso_step) */
/* Errors. */
#define ARSO_ERR_NULL (-1)             /* a required pointer was NULL */
#define ARSO_ERR_NON_FINITE (-2)       /* a parameter or matrix entry NaN/infinite (or a derived gain overflowed) */
#define ARSO_ERR_NOT_POSITIVE (-3)     /* mass, force constant, bandwidth, sample time or a limit not > 0 */
#define ARSO_ERR_NEGATIVE (-4)         /* a friction parameter < 0 */
#define ARSO_ERR_INVALID_BOUNDS (-5)   /* a bound with min > max */
#define ARSO_ERR_INVALID_ARGUMENT (-6) /* form, DOB order or flags out of range, a misaligned pointer, or a
                                        * bandwidth x sample time so small that a gain underflows to 0 */
#define ARSO_ERR_NOT_INITIALISED (-7)  /* arso_init has not succeeded yet */
#define ARSO_ERR_BUSY (-8)             /* re-entrant call: another call holds the estimator (Concurrency) */
#define ARSO_ERR_UNSTABLE (-9)         /* ARSO_INIT_REQUIRE_STABLE given and the error matrix is unstable */
#define ARSO_ERR_SAMPLE_TIME_MISMATCH (-10) /* DOB and RFOB sample times differ */
#define ARSO_ERR_SIZE_MISMATCH (-11)   /* generated design's state count != arso_nx() (arso_design_init, law init) */
#define ARSO_ERR_NO_FEEDBACK (-12)     /* arso_control_step before arso_feedback_init succeeded */
#define ARSO_ERR_UNSUPPORTED (-13)     /* ARSO_INIT_REQUIRE_STABLE, library built without stability-check */

/* Flags of arso_init. */
#define ARSO_INIT_REQUIRE_STABLE 1u /* refuse a design whose error matrix has spectral radius >= 1
                                     * (library built with the cargo feature stability-check) */

/* Observer form (the `form` argument of arso_init). */
#define ARSO_FORM_PREDICTOR 0 /* x_hat[k|k-1]; k is the predictor gain */
#define ARSO_FORM_CURRENT 1   /* x_hat[k|k]; k is the filter gain */

/* Disturbance observer: nominal actuator m_n x'' = k_fn i - d. */
typedef struct {
    float mass;           /* nominal actuator mass m_n (kg), > 0 */
    float force_constant; /* nominal force constant k_fn (N/A), > 0 */
    float bandwidth;      /* g (rad/s), > 0; poles at exp(-g Ts) */
    float sample_time;    /* Ts (s), > 0 */
    int32_t order;        /* 2: the paper's structure; 3: augmented disturbance state */
} arso_dob_params_t;

/* Reaction force observer (the paper's eq. 10, exact discrete pole). */
typedef struct {
    float bandwidth;            /* g_reac (rad/s), > 0 */
    float sample_time;          /* Ts (s), > 0 */
    float mass_error;           /* identified m - m_n (kg) */
    float force_constant_error; /* identified k_f - k_fn (N/A) */
    float viscous;              /* viscous friction (N s/m), >= 0 */
    float coulomb;              /* Coulomb friction (N), >= 0 */
    float coulomb_velocity;     /* smoothing velocity (m/s), >= 0; 0 = sign function */
} arso_rfob_params_t;

/* Physical ranges; samples outside are clamped to them and counted. */
typedef struct {
    float position_min, position_max; /* encoder (m) */
    float current_min, current_max;   /* current (A) */
} arso_bounds_t;

/*
 * Configures (or reconfigures) the estimator and starts it from a zero state.
 *
 * Matrices are row-major float arrays for
 *     x_hat[k+1] = phi x_hat[k] + gamma0 u[k] + gamma1 u[k+1] + k (y[k] - c x_hat[k] - d u[k]),
 *     u = [x_a, v_hat_a, i_a],  y = f_hat_reac:
 * phi NX x NX, gamma0 and gamma1 NX x 3, c 1 x NX, d 1 x 3, k NX x 1 (NX = ARSO_NX; at the
 * default 8: 64, 24, 24, 8, 3 and 8 floats).
 * form: ARSO_FORM_PREDICTOR or ARSO_FORM_CURRENT. bounds may be NULL (no clamping).
 * dob->sample_time must equal rfob->sample_time (ARSO_ERR_SAMPLE_TIME_MISMATCH).
 * flags: 0, or ARSO_INIT_REQUIRE_STABLE to refuse (ARSO_ERR_UNSTABLE) a design whose error
 * matrix phi - k c (predictor) or phi (I - k c) (current) has spectral radius >= 1; the
 * check squares an NX x NX matrix 48 times, once, at init. It is compiled in only with the
 * cargo feature `stability-check` (about 8.5 KB more flash, and 2352 instead of 868 B of
 * stack at init, on a Cortex-M4F at 8 states); the default build returns ARSO_ERR_UNSUPPORTED for the flag and configures
 * nothing, and does not check stability at all with flags 0: an unstable design is then
 * accepted and its estimate diverges. arso.to_c checks stability when it writes a design,
 * so generated code passes 0 unless asked to check again on the target.
 * Every input is validated before anything changes; on error the previous configuration
 * and state (if any) stay as they were. The new gains are then built in the estimator's own
 * memory: an arso_step from an interrupt meanwhile returns ARSO_ERR_BUSY.
 * Returns ARSO_OK or a negative ARSO_ERR_* code: ARSO_ERR_NULL, ARSO_ERR_NON_FINITE,
 * ARSO_ERR_NOT_POSITIVE, ARSO_ERR_NEGATIVE, ARSO_ERR_INVALID_BOUNDS, ARSO_ERR_INVALID_ARGUMENT,
 * ARSO_ERR_BUSY, ARSO_ERR_UNSTABLE, ARSO_ERR_SAMPLE_TIME_MISMATCH or ARSO_ERR_UNSUPPORTED.
 */
int32_t arso_init(const float *phi, const float *gamma0, const float *gamma1, const float *c, const float *d,
                  const float *k, int32_t form, const arso_dob_params_t *dob, const arso_rfob_params_t *rfob,
                  const arso_bounds_t *bounds, uint32_t flags);

/* Replaces the bounds of the running estimator; its state and counters are kept. bounds
 * must not be NULL (re-initialise to remove bounds). Returns ARSO_OK, ARSO_ERR_NULL,
 * ARSO_ERR_INVALID_BOUNDS, ARSO_ERR_NOT_INITIALISED or ARSO_ERR_BUSY (then nothing changes). */
int32_t arso_set_bounds(const arso_bounds_t *bounds);

/*
 * One sample. x_a: encoder position (m) read now; i_a: current (A) commanded now and held
 * until the next call (the estimator keeps it for the next sample's DOB/RFOB).
 * Writes the ARSO_NX estimated states to x_hat_out (the previous estimate if the sample is
 * rejected) and returns ARSO_STATUS_* (1..4), or ARSO_ERR_NULL / ARSO_ERR_NOT_INITIALISED /
 * ARSO_ERR_INVALID_ARGUMENT (misaligned) / ARSO_ERR_BUSY, in which case nothing is written and
 * nothing changes. A rejected sample (3 or 4) is one that never happened: the next one
 * continues from the state before it. Bounds, if set, clamp before the step (status 2).
 * Recovery: on the 10th status-4 sample in a row the estimator re-primes itself, and the
 * next sample starts it afresh, as after arso_reset() but with the counters kept (a state
 * that absorbed absurd but finite samples could otherwise refuse every later one).
 * Never allocates, never panics; constant time.
 */
int32_t arso_step(float x_a, float i_a, float *x_hat_out);

/* Samples rejected since arso_init/arso_reset. Returns 0 before init, and also 0 while an
 * arso_step (or any other call) is running, i.e. when called from an interrupt that
 * preempted it: that 0 is not a count. Read the counters from the context that calls
 * arso_step, or after it returns. */
uint32_t arso_rejected(void);

/* Samples clamped to the bounds since arso_init/arso_reset; 0 before init and while a call
 * is running, as for arso_rejected(). */
uint32_t arso_clamped(void);

/* Intermediate signals of the last sample used (status 1 or 2): v_hat_a (m/s), d_hat (N),
 * f_hat_reac (N); 0 after arso_init/arso_reset. Returns ARSO_OK, or ARSO_ERR_NULL /
 * ARSO_ERR_INVALID_ARGUMENT (misaligned) / ARSO_ERR_NOT_INITIALISED / ARSO_ERR_BUSY, in which
 * case nothing is written. */
int32_t arso_signals(float *velocity, float *disturbance, float *reaction_force);

/*
 * Configures (or reconfigures) the state-feedback law
 *     i = -(actuator_gain . [x_a, v_hat_a] + gain . x_hat) - delay_gain * p + reference_gain * r,
 * clipped to +-*current_limit, where p is the command being applied during this interval
 * (computed at the last sample) and r the reference (m); no integral action (add it with
 * arso_feedback_integral). actuator_gain: 2 floats (A/m, A s/m; zero for an observer that
 * estimates x_a and v_a itself); gain: ARSO_NX floats; current_limit: NULL for no
 * saturation, else a pointer to the limit (A, > 0). Needs no arso_init first, and
 * arso_init / arso_reset keep it (they clear the pending command and the integral).
 * Every input is validated; returns ARSO_OK or ARSO_ERR_NULL / ARSO_ERR_INVALID_ARGUMENT
 * (misaligned) / ARSO_ERR_NON_FINITE / ARSO_ERR_NOT_POSITIVE (limit) / ARSO_ERR_BUSY, in
 * which case the previous law and pending command stay as they were. Clears the pending
 * command and the integral on success.
 */
int32_t arso_feedback_init(const float *actuator_gain, const float *gain, float reference_gain, float delay_gain,
                           const float *current_limit);

/*
 * Adds integral action to the law configured by arso_feedback_init (which removes it again):
 *     z[k+1] = z[k] + sample_time * (r - integral_output . x_hat)   (m s),
 * added to the command as + integral_gain * z (A/(m s); > 0 pushes the current up while the
 * last mass is short of r). z is held while the unclipped command is beyond the current
 * limit and the error pushes it further (conditional integration: no windup), and, unless
 * integral_limit is NULL, clamped to |integral_gain * z| <= *integral_limit (A, > 0).
 * integral_output: ARSO_NX floats (one-hot on the last mass's position). Clears z, keeps the
 * pending command. Returns ARSO_OK or ARSO_ERR_NULL / ARSO_ERR_INVALID_ARGUMENT /
 * ARSO_ERR_NON_FINITE / ARSO_ERR_NOT_POSITIVE (sample_time, limit) / ARSO_ERR_NO_FEEDBACK /
 * ARSO_ERR_BUSY, in which case nothing changes.
 */
int32_t arso_feedback_integral(const float *integral_output, float integral_gain, float sample_time,
                               const float *integral_limit);

/*
 * One sample of the controlled axis. x_a: encoder position (m) read now; reference: wanted
 * position of the last mass (m). Writes to *current_out the current (A) to command now and
 * hold until the next call: the law's output of the previous call (0 at the first call
 * after arso_init, arso_reset or arso_feedback_init). Then runs the estimator on x_a and
 * that current and computes the next command from the estimate. The current is never NaN:
 * a sample the estimator rejects (status 3 or 4) or a non-finite reference holds the
 * command and the integral; in a clamped sample (2) the law's actuator_gain term takes x_a
 * clamped, as the estimator did. x_hat_out may be NULL; otherwise
 * the ARSO_NX estimated states are written to it. Returns ARSO_STATUS_* (1..4), or
 * ARSO_ERR_NULL (current_out) / ARSO_ERR_INVALID_ARGUMENT / ARSO_ERR_NOT_INITIALISED /
 * ARSO_ERR_NO_FEEDBACK / ARSO_ERR_BUSY, in which case nothing is written and nothing
 * changes. Never allocates, never panics; constant time.
 */
int32_t arso_control_step(float x_a, float reference, float *current_out, float *x_hat_out);

/* Starts over from the zero state with the same gains and bounds; counters restart; no
 * command pending, integral zero (a configured law is kept). Returns ARSO_OK,
 * ARSO_ERR_NOT_INITIALISED or ARSO_ERR_BUSY (then nothing changes). */
int32_t arso_reset(void);

/* Number of states the library was built for (its ARSO_NX). */
uint32_t arso_nx(void);

/* Bytes of static RAM the estimator occupies (gains, state, law and guard; all in .bss), in
 * the layout of the target the library was built for: 920 at 8 states (1040 at 9) on the
 * Cortex-M4F, 1168 (1312) on x86-64, where the observer's matrices are 16-byte aligned for
 * SSE2 and its step keeps a stacked copy of the input matrices (docs/firmware.md, "Static RAM"). */
uint32_t arso_footprint(void);

#ifdef __cplusplus
}
#endif

#endif /* ARSO_H */
