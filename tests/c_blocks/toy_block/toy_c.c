/* toy_c.c: a toy model for tests/c_blocks/test_c_block_types.py, with a Boolean, an Integer
 * and a String parameter and Boolean and Integer outputs: y = enabled ? gain u : 0. */
#include <stdio.h>
#include <string.h>

#include "fmu_model.h"

size_t model_workspace_size(void) { return 1; }

int model_prepare(const FmuValues *v, void *workspace, char *message, size_t size)
{
    (void)workspace;
    if (v->values[VR_repeat] < 1.0) {
        snprintf(message, size, "parameter repeat = %d: must be >= 1", (int)v->values[VR_repeat]);
        return 1;
    }
    return 0;
}

static void outputs(FmuValues *v)
{
    double sum = 0.0;
    int k, repeat = (int)v->values[VR_repeat];
    for (k = 0; k < repeat; ++k)
        sum += v->values[VR_gain] * v->values[VR_u];
    v->values[VR_y] = v->values[VR_enabled] != 0.0 ? sum / repeat : 0.0;
    v->values[VR_positive] = v->values[VR_y] > 0.0;
    v->values[VR_label_length] = (double)strlen(v->strings[FMU_VARIABLES[VR_label].string_slot]);
}

void model_start(FmuValues *v, void *workspace)
{
    (void)workspace;
    outputs(v);
}

int model_step(FmuValues *v, void *workspace, double h, char *message, size_t size)
{
    (void)workspace;
    (void)h;
    (void)message;
    (void)size;
    outputs(v);
    return 0;
}
