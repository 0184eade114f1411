/*
 * Minimal bare-metal start-up for the QEMU test image (mps2-an386, Cortex-M4F): vector
 * table, .data copy, .bss zeroing, FPU enable, and exit through semihosting. Written here
 * rather than taken from cortex-m-rt because the image's main is C and the whole start-up
 * is these few lines.
 */
#include <stdint.h>

#include "semihost.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)

__attribute__((noreturn)) void reset_handler(void) {
    /* Full access to CP10 and CP11 (the FPU) before any floating-point instruction. */
    SCB_CPACR |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    volatile uint32_t *src = &_sidata;
    for (volatile uint32_t *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (volatile uint32_t *dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    semihost_exit(main());
}

__attribute__((noreturn)) static void fault_handler(void) {
    semihost_write("FAIL: processor fault\n");
    semihost_exit(1);
}

typedef void (*vector_t)(void);

/* Initial stack pointer, then reset, NMI, HardFault, MemManage, BusFault, UsageFault. */
__attribute__((section(".vectors"), used)) const vector_t vectors[7] = {
    (vector_t)(uintptr_t)&_estack, reset_handler, fault_handler, fault_handler,
    fault_handler,                 fault_handler, fault_handler,
};
