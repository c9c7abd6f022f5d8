/* mps2.h: the firmware example's measurements on QEMU's MPS2 boards (included by firmware.c when
 * built with -DFLEXARM_MPS2; startup.c and mps2.ld are the rest of the port).
 *
 * Instructions: QEMU run with `-icount shift=0` advances its virtual clock 1 ns per instruction,
 * and SysTick (processor clock) counts that clock down. The instructions per count are
 * calibrated at start-up on a loop of a known number of instructions, so the figure does not
 * depend on the board's clock; a SysTick read is 1 count, so each call's figure is within one
 * count, and the sum over thousands of calls averages that out.
 * Stack: before a measured call the free stack below the caller is painted with a pattern; the
 * lowest word changed afterwards tells how deep the call went (from the caller's stack pointer).
 * Printed as `#` lines after the CSV (the comparison with the host drops them). */
#ifndef FLEXARM_MPS2_H
#define FLEXARM_MPS2_H

#include <stdint.h>
#include <stdio.h>

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define MPS2_PAINT 0xC5AC5AC5u

extern uint32_t __stack_limit[];

static uint64_t mps2_counts; /* SysTick counts inside the measured calls, summed */
static uint32_t mps2_calls;
static uint32_t mps2_mark;
static uint32_t mps2_sp;
static uint32_t mps2_step_stack;
static double mps2_instr_per_count;

static uint32_t mps2_now(void)
{
    return SYST_CVR; /* counts down from 0xFFFFFF */
}

static uint32_t mps2_elapsed(uint32_t from, uint32_t to)
{
    return (from - to) & 0xFFFFFFu;
}

/* Paints the free stack (up to 64 bytes below the caller's frame); returns the stack pointer. */
static uint32_t mps2_paint(void)
{
    uint32_t sp;
    uint32_t *p;
    __asm volatile("mov %0, sp" : "=r"(sp));
    for (p = __stack_limit; (uint32_t)(uintptr_t)p < sp - 64u; ++p) {
        *p = MPS2_PAINT;
    }
    return sp;
}

/* The bytes of stack used below `sp` since it was painted. */
static uint32_t mps2_used(uint32_t sp)
{
    const uint32_t *p = __stack_limit;
    while (*p == MPS2_PAINT) {
        ++p;
    }
    return sp - (uint32_t)(uintptr_t)p;
}

static void mps2_start(void)
{
    uint32_t t0, t1, n = 4000000u;
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5u; /* enable, processor clock, no interrupt */
    t0 = mps2_now();
    /* 2 instructions per iteration (subs, bne): 8e6 instructions, well inside one wrap of the
     * 24-bit counter at the boards' 25 MHz (2^24 counts = 671e6 instructions). */
    __asm volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    t1 = mps2_now();
    mps2_instr_per_count = 8000000.0 / (double)mps2_elapsed(t0, t1);
}

#define BOARD_TICK_BEGIN()                                                \
    do {                                                                  \
        mps2_sp = mps2_paint();                                           \
        mps2_mark = mps2_now();                                           \
    } while (0)
#define BOARD_TICK_END()                                                  \
    do {                                                                  \
        uint32_t now_ = mps2_now(), used_;                                \
        mps2_counts += mps2_elapsed(mps2_mark, now_);                     \
        ++mps2_calls;                                                     \
        used_ = mps2_used(mps2_sp);                                       \
        if (used_ > mps2_step_stack) {                                    \
            mps2_step_stack = used_;                                      \
        }                                                                 \
    } while (0)

static void mps2_report(uint32_t init_stack)
{
    printf("# instructions per tick: %.0f (%lu ticks; %.3f instructions per SysTick count)\n",
           (double)mps2_counts * mps2_instr_per_count / (double)mps2_calls,
           (unsigned long)mps2_calls, mps2_instr_per_count);
    printf("# stack bytes: init %lu, step %lu\n", (unsigned long)init_stack,
           (unsigned long)mps2_step_stack);
}

#endif
