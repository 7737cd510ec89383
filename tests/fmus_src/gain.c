/* Gain: y = k u + rate t, direct feedthrough of u (declared in ModelStructure).
 * Real: 0 u (input), 1 k (parameter), 2 rate (parameter), 3 y (output). */
#define NR 4
#define NI 0
#define NB 0
#define NS 0

static void model_start(Model *m) { m->r[0] = 1.0; m->r[1] = 2.0; m->r[2] = 0.0; }
static void model_outputs(Model *m) { m->r[3] = m->r[1] * m->r[0] + m->r[2] * m->time; }
static fmi2Status model_step(Model *m, fmi2Real t, fmi2Real h) { m->time = t + h; return fmi2OK; }
