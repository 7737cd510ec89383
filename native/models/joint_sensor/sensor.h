/* A robot's joint encoders (the Python reference sensor_fmu/encoder.py: the same operations in the
 * same order).  sensor_joints.h, written by the build, gives SENSOR_JOINTS. */
#ifndef ARMCOSIM_SENSOR_H
#define ARMCOSIM_SENSOR_H

#include <stdint.h>

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define sensor_start ARMCOSIM_SYMBOL(sensor_start)
#define sensor_sample ARMCOSIM_SYMBOL(sensor_sample)
#define sensor_outputs ARMCOSIM_SYMBOL(sensor_outputs)

#include "sensor_joints.h"

#define SENSOR_MAX_DELAY 1000          /* encoder.MAX_DELAY */

typedef struct {
    int counts, delay, seed;
    double noise, velocity_filter;
} SensorSettings;

typedef struct {
    SensorSettings settings;
    uint64_t state;                                     /* splitmix64 */
    int started;
    double previous[SENSOR_JOINTS], velocity[SENSOR_JOINTS];
    int oldest;                                         /* the delay line is a ring of delay + 1 entries */
    double line[SENSOR_MAX_DELAY + 1][2 * SENSOR_JOINTS];
} EncoderBank;

void sensor_start(EncoderBank *bank, const SensorSettings *settings);
/* Measure the angles at a sample; h: the step (s). */
void sensor_sample(EncoderBank *bank, const double *angle, double h);
/* out = (q_m, dq_m) of delay samples before; zeros before the first sample. */
void sensor_outputs(const EncoderBank *bank, double *out);

#endif
