/* Host check that generated code refuses a library built for another state count: linked
 * with a design of one size and the library of another, arso_design_init must return
 * ARSO_ERR_SIZE_MISMATCH and leave the estimator unconfigured. */
#include <stdio.h>

#include DESIGN_HEADER

int main(void) {
    int32_t code = arso_design_init();
    float x[ARSO_NX];
    int32_t step = arso_step(0.0f, 0.0f, x);
    if (code != ARSO_ERR_SIZE_MISMATCH || step != ARSO_ERR_NOT_INITIALISED) {
        fprintf(stderr, "FAIL: a %d-state design on a %u-state library: init %d, step %d\n", ARSO_NX, arso_nx(), code,
                step);
        return 1;
    }
    printf("size check: a %d-state design on the %u-state library is refused (ARSO_ERR_SIZE_MISMATCH)\n", ARSO_NX,
           arso_nx());
    return 0;
}
