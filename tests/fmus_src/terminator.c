/* Terminator: x = t^2 until t reaches stop_at, where doStep returns fmi2Discard with fmi2Terminated
 * true (the FMU asks to end the simulation), having advanced to stop_at when that falls inside the
 * step (fmi2LastSuccessfulTime). Its first step returns fmi2Warning with a message.
 * With pending_polls > 0 every doStep returns fmi2Pending, and fmi2GetStatus(fmi2DoStepStatus)
 * says pending that many times before the step is done (an asynchronous FMU).
 * Real: 0 stop_at (parameter), 1 x (output). Integer: 0 steps (output), 1 pending_polls (parameter). */
#define NR 2
#define NI 2
#define NB 0
#define NS 0

static void model_start(Model *m) { m->r[0] = 0.35; m->i[1] = 0; }
static void model_outputs(Model *m) { m->r[1] = m->time * m->time; }

static fmi2Status model_step(Model *m, fmi2Real t, fmi2Real h) {
    if (t + h > m->r[0] + 1e-12) {
        if (m->r[0] > t) { m->time = m->r[0]; m->i[0] += 1; }    /* a partial step, up to stop_at */
        m->terminated = fmi2True;
        say(m, fmi2Discard, "stop_at = %g reached at t = %g: asking to terminate", m->r[0], t);
        return fmi2Discard;
    }
    m->time = t + h;
    m->i[0] += 1;
    if (m->i[1] > 0) { m->pending_polls = m->i[1]; return fmi2Pending; }
    if (m->i[0] == 1) { say(m, fmi2Warning, "first step: a warning for the master to log"); return fmi2Warning; }
    return fmi2OK;
}
