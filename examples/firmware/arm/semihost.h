/* Semihosting (ARM's debug-monitor calls, which QEMU serves with -semihosting). */
#ifndef SEMIHOST_H
#define SEMIHOST_H

#include <stdint.h>

/* Writes a NUL-terminated string to the host's stdout. */
void semihost_write(const char *text);
/* Ends the QEMU run: status 0 exits QEMU with 0, anything else with 1. */
__attribute__((noreturn)) void semihost_exit(int status);

#endif
