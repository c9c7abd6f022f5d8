/* firmware.c: the flexarm-rt controller as firmware would run it, against the plant stepped in C.
 *
 * The controller is the one `flexarm export SCENARIO --out DIR` wrote into DIR/controller.h
 * (FLEXARM_CONTROLLER_CONFIG_INIT); the plant, the converters and the run's length come from
 * DIR/plant.h: the exact one-tick map of the plant (PHI, PSI_DRIVE, the matrix exponential the
 * sampled-data simulation uses), so this program only multiplies 4x4 matrices. Each tick:
 *
 *   plant state ──► sensors ──► A/D (12-bit codes) ──► flexarm_rt_step_counts ──► D/A ──► held ──► plant
 *
 * The D/A is driven by the controller's own code, out.dac_counts (2048 = zero), when the board
 * has the 12-bit D/A the controller models: the code the simulation used, so the C run and
 * `flexarm simulate` agree only if it is. control_tick() is what a timer interrupt runs: the only
 * code that touches the controller; the main loop reads what it publishes and asks for a reset
 * through a flag (flexarm_rt.h, flexarm_rt_step: "From an interrupt").
 *
 * It prints one CSV row per tick: the same rows as `flexarm simulate SCENARIO` (response.csv),
 * to 17 significant digits. C99; no heap: the controller lives in a static FlexarmRtController.
 * Build: examples/firmware/README.md (or the Makefile beside this file). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "flexarm_rt.h"
#include "controller.h"
#include "plant.h"

#ifdef FLEXARM_MPS2
/* QEMU's MPS2 boards (mps2/): instructions and stack of the library's calls, as `#` lines. */
#include "mps2.h"
#define BOARD_START() mps2_start()
#define BOARD_PAINT() mps2_paint()
#define BOARD_USED(sp) mps2_used(sp)
#define BOARD_REPORT(init_stack) mps2_report(init_stack)
#else
#define BOARD_START() ((void)0)
#define BOARD_PAINT() 0u
#define BOARD_USED(sp) ((void)(sp), 0u)
#define BOARD_REPORT(init_stack) ((void)(init_stack))
#define BOARD_TICK_BEGIN() ((void)0)
#define BOARD_TICK_END() ((void)0)
#endif

#define DEG_PER_RAD (180.0 / 3.141592653589793)

/* Zeroed (static storage), as flexarm_rt_init requires. */
static FlexarmRtController controller;
/* The one object of the exported configuration. */
static const FlexarmRtConfig config = FLEXARM_CONTROLLER_CONFIG_INIT;

/* What the tick publishes for the main loop, and the main loop's reset request. */
static volatile uint32_t published_state;
static volatile uint32_t published_fault;
static volatile int reset_requested;

#if FLEXARM_PLANT_ADC_BITS == 12
/* The timer interrupt's body: one tick from the three A/D codes; `*o` is the tick's own output. */
static int32_t control_tick(uint16_t hub, uint16_t strain, uint16_t accel, uint32_t frame,
                            FlexarmRtOutput *o)
{
    int32_t rc;
    if (reset_requested) {
        reset_requested = 0;
        (void)flexarm_rt_reset(&controller);
    }
    BOARD_TICK_BEGIN();
    rc = flexarm_rt_step_counts(&controller, hub, strain, accel, frame, o);
    BOARD_TICK_END();
    published_state = o->state;
    published_fault = o->fault;
    return rc;
}
#endif

/* A bits-bit mid-tread converter of one LSB `lsb`: the code nearest v/lsb (half away from zero),
 * clipped to [-2^(bits-1), 2^(bits-1) - 1]; NaN reads as code 0. Returns the code. */
static double quantise_code(double v, double lsb, int bits)
{
    double half = ldexp(1.0, bits - 1);
    double c;
    if (v != v) {
        return 0.0;
    }
    c = round(v / lsb);
    if (c > half - 1.0) {
        c = half - 1.0;
    } else if (c < -half) {
        c = -half;
    }
    return c;
}

#if FLEXARM_PLANT_ADC_BITS != 12 || FLEXARM_PLANT_DAC_BITS != 12
/* The converter's output value (an ideal one when bits = 0). */
static double convert(double v, double lsb, int bits)
{
    return bits > 0 ? quantise_code(v, lsb, bits) * lsb : v;
}
#endif

int main(void)
{
    FlexarmRtError error;
    FlexarmRtOutput o;
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    double held = FLEXARM_PLANT_REST_DRIVE;
    uint32_t k;
    int i, j;
    uint32_t sp, init_stack;
    int32_t rc;
    BOARD_START();
    sp = BOARD_PAINT();
    rc = FLEXARM_RT_INIT(&controller, &config, &error);
    init_stack = BOARD_USED(sp);
    if (rc != FLEXARM_RT_OK) {
        fprintf(stderr, "flexarm_rt_init: %s in field `%s` (value %g)\n",
                flexarm_rt_error_name(rc), error.field, error.value);
        return 1;
    }
    /* The columns of response.csv of the same names (the drive in deg/s, or deg for a position drive). */
    printf("t_s,command_deg,corrected_command_deg,servo_deg,arm_deg,%s,fault\n",
           FLEXARM_PLANT_POSITION_DRIVE ? "drive_command_deg" : "drive_command_deg_s");
    for (k = 0; k <= FLEXARM_PLANT_TICKS; ++k) {
        const double *r = FLEXARM_PLANT_ACCEL_ROW;
        double hub = s[0];
        double accel = r[0] * s[0] + r[1] * s[1] + r[2] * s[2] + r[3] * s[3];
        double deflection = s[2] - hub;
        double drive, applied, w, next[4];
        accel = accel + FLEXARM_PLANT_ACCEL_BIAS_RAD_S2;
#if FLEXARM_PLANT_ADC_BITS == 12
        /* The board's 12-bit A/D: codes 0..4095, zero at 2048 (the controller's scaling). */
        rc = control_tick((uint16_t)(quantise_code(hub, FLEXARM_PLANT_ADC_LSB[0], 12) + 2048.0),
                          (uint16_t)(quantise_code(deflection, FLEXARM_PLANT_ADC_LSB[1], 12) + 2048.0),
                          (uint16_t)(quantise_code(accel, FLEXARM_PLANT_ADC_LSB[2], 12) + 2048.0),
                          k, &o);
#else
        BOARD_TICK_BEGIN();
        rc = flexarm_rt_step(&controller,
                             convert(hub, FLEXARM_PLANT_ADC_LSB[0], FLEXARM_PLANT_ADC_BITS),
                             convert(deflection, FLEXARM_PLANT_ADC_LSB[1], FLEXARM_PLANT_ADC_BITS),
                             convert(accel, FLEXARM_PLANT_ADC_LSB[2], FLEXARM_PLANT_ADC_BITS),
                             k, &o);
        BOARD_TICK_END();
        published_state = o.state;
        published_fault = o.fault;
#endif
        if (rc != FLEXARM_RT_OK) {
            fprintf(stderr, "flexarm_rt_step: %s\n", flexarm_rt_error_name(rc));
            return 1;
        }
#if FLEXARM_PLANT_DAC_BITS == 12
        /* The board's 12-bit D/A, written with the controller's code: it outputs
         * (code - 2048) LSB. */
        drive = ((double)o.dac_counts - 2048.0) * FLEXARM_PLANT_DAC_LSB;
#else
        /* Another converter: the board scales out.drive itself. */
        drive = convert(o.drive, FLEXARM_PLANT_DAC_LSB, FLEXARM_PLANT_DAC_BITS);
#endif
        printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u\n", (double)k * FLEXARM_PLANT_SAMPLE_S,
               o.reference_rad * DEG_PER_RAD, o.conditioned_rad * DEG_PER_RAD, hub * DEG_PER_RAD,
               s[2] * DEG_PER_RAD, drive * DEG_PER_RAD, (unsigned)o.fault);
        if (k == FLEXARM_PLANT_TICKS) {
            break;
        }
        if (FLEXARM_PLANT_COMPUTATION_DELAY) {
            applied = held;
            held = drive;
        } else {
            applied = drive;
        }
        if (!FLEXARM_PLANT_POSITION_DRIVE) {
            if (applied > FLEXARM_PLANT_VELOCITY_LIMIT_RAD_S) {
                applied = FLEXARM_PLANT_VELOCITY_LIMIT_RAD_S;
            } else if (applied < -FLEXARM_PLANT_VELOCITY_LIMIT_RAD_S) {
                applied = -FLEXARM_PLANT_VELOCITY_LIMIT_RAD_S;
            }
        }
        /* The exact ZOH step over one tick. */
        w = FLEXARM_PLANT_INPUT_GAIN_PER_S * applied / FLEXARM_PLANT_TIME_CONSTANT_S;
        for (i = 0; i < 4; ++i) {
            double acc = 0.0;
            for (j = 0; j < 4; ++j) {
                acc += FLEXARM_PLANT_PHI[i][j] * s[j];
            }
            next[i] = acc + FLEXARM_PLANT_PSI_DRIVE[i] * w;
        }
        for (i = 0; i < 4; ++i) {
            s[i] = next[i];
        }
    }
    BOARD_REPORT(init_stack);
    /* The main loop's view: what the tick published. */
    if (published_state != FLEXARM_RT_STATE_RUNNING) {
        fprintf(stderr, "the controller stopped: fault %s\n", flexarm_rt_fault_name(published_fault));
    }
    return 0;
}
