/* startup.c: the reset path of the firmware example on QEMU's MPS2 boards (mps2.ld).
 *
 *   reset → reset_handler: copy .data from flash, zero .bss, enable the FPU,
 *           open the semihosting console, main(), exit(main's status) through semihosting.
 *
 * The vector table holds the initial stack pointer and the handlers the core needs before main:
 * every fault parks in fault_handler (QEMU's -d int shows which). No interrupt is used: the
 * example steps the controller from its main loop, and SysTick only counts (mps2.h). */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __data_start[], __data_end[], __data_load[], __bss_start[], __bss_end[];
extern uint32_t __stack_top[];
extern int main(void);
extern void initialise_monitor_handles(void); /* newlib's librdimon: the semihosting files */

void reset_handler(void);
void fault_handler(void);

void fault_handler(void)
{
    for (;;) {
    }
}

/* The Cortex-M vector table: [0] the initial stack pointer, [1] reset, [2] NMI, [3] HardFault,
 * [4] MemManage, [5] BusFault, [6] UsageFault, then reserved and the system handlers. */
__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)__stack_top,
    reset_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    0, 0, 0, 0,
    fault_handler, /* SVCall */
    fault_handler, /* DebugMonitor */
    0,
    fault_handler, /* PendSV */
    fault_handler, /* SysTick (its interrupt stays disabled) */
};

void reset_handler(void)
{
    uint32_t *src = __data_load, *dst = __data_start;
    while (dst < __data_end) {
        *dst++ = *src++;
    }
    for (dst = __bss_start; dst < __bss_end; ++dst) {
        *dst = 0;
    }
    /* CPACR: full access to the coprocessors CP10 and CP11 (the FPU), before any float code. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    initialise_monitor_handles();
    exit(main());
}
