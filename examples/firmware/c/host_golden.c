/* Host side of the bit-exact check: the reference run of golden_run.h on this machine
 * (built with -DDESIGN_HEADER='"NAME.h"' and linked with the host library and NAME.c). */
#include <stdio.h>

#include "golden_run.h"

#ifndef DESIGN_INIT
#error "define DESIGN_INIT to the generated init function (e.g. arso_design_init)"
#endif

static void emit(const char *line) { fputs(line, stdout); }

int main(void) { return golden_run(DESIGN_INIT, emit); }
