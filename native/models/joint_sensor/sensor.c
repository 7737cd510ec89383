#include "sensor.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

static uint64_t splitmix64(uint64_t *state) {
    uint64_t z;
    *state += 0x9E3779B97F4A7C15ULL;
    z = *state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double standard_normal(uint64_t *state) {
    uint64_t first = splitmix64(state), second = splitmix64(state);
    double u1 = 1.0 - (double)(first >> 11) * 0x1.0p-53;
    double u2 = (double)(second >> 11) * 0x1.0p-53;
    return sqrt(-2.0 * log(u1)) * cos(TWO_PI * u2);
}

static double quantised(double angle, int counts) {
    double resolution;
    if (counts == 0)
        return angle;
    resolution = TWO_PI / counts;
    return resolution * floor(angle / resolution + 0.5);
}

void sensor_start(EncoderBank *bank, const SensorSettings *settings) {
    memset(bank, 0, sizeof *bank);
    bank->settings = *settings;
    bank->state = (uint64_t)(int64_t)settings->seed;    /* two's complement of a negative seed */
}

void sensor_sample(EncoderBank *bank, const double *angle, double h) {
    const SensorSettings *s = &bank->settings;
    double entry[2 * SENSOR_JOINTS];
    int i, k;
    for (i = 0; i < SENSOR_JOINTS; i++) {
        double z = standard_normal(&bank->state);
        double q = quantised(angle[i] + s->noise * z, s->counts);
        double raw = bank->started ? (q - bank->previous[i]) / h : 0.0;
        double v = (s->velocity_filter == 0.0 || !bank->started) ? raw :
            bank->velocity[i] + h / (s->velocity_filter + h) * (raw - bank->velocity[i]);
        entry[i] = q;
        entry[SENSOR_JOINTS + i] = v;
    }
    for (i = 0; i < SENSOR_JOINTS; i++) {
        bank->previous[i] = entry[i];
        bank->velocity[i] = entry[SENSOR_JOINTS + i];
    }
    if (!bank->started) {
        for (k = 0; k <= s->delay; k++)
            memcpy(bank->line[k], entry, sizeof entry);
        bank->oldest = 0;
        bank->started = 1;
    } else {                            /* the newest replaces the oldest, which moves on by one */
        memcpy(bank->line[bank->oldest], entry, sizeof entry);
        bank->oldest = (bank->oldest + 1) % (s->delay + 1);
    }
}

void sensor_outputs(const EncoderBank *bank, double *out) {
    if (bank->started)
        memcpy(out, bank->line[bank->oldest], sizeof bank->line[0]);
    else
        memset(out, 0, sizeof bank->line[0]);
}
