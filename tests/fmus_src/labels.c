/* Labels: String, Enumeration and Boolean variables.
 * String: 0 text_in (input), 1 label (output: the step count, with a comma and quotes to test CSV),
 *         2 echo (output = text_in, direct feedthrough).
 * Integer/Enumeration Mode (1 Low, 2 High): 0 mode (output, alternates), 1 mode_in (input),
 *         2 mode_echo (output = mode_in, feedthrough). Boolean: 0 high (output: mode is High).
 * Real: 0 t_out (output = time). */
#define NR 1
#define NI 3
#define NB 1
#define NS 3

static int steps_of(Model *m) { return (int)(m->time * 1000.0 + 0.5); }
static void model_start(Model *m) { m->i[1] = 1; }
static void model_outputs(Model *m) {
    char text[64];
    snprintf(text, sizeof text, "step %d, \"ms\"", steps_of(m));
    set_text(m, 1, text);
    set_text(m, 2, m->s[0]);
    m->i[0] = 1 + steps_of(m) % 2;
    m->i[2] = m->i[1];
    m->b[0] = m->i[0] == 2;
    m->r[0] = m->time;
}
static fmi2Status model_step(Model *m, fmi2Real t, fmi2Real h) { m->time = t + h; return fmi2OK; }
