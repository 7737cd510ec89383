/* Events (FMI 3.0, hasEventMode): count goes up at the time events k period (k = 1, 2, ...), which
 * fall inside communication steps. Used in event mode, doStep asks for event handling and only
 * fmi3UpdateDiscreteStates counts (updates counts its calls); otherwise doStep counts itself.
 * level = count / 2. The FMU asks to terminate at stop_at (doStep ends there) or once count
 * reaches stop_after (> 0) in an event update. A step that ends after warn_from returns fmi3Warning;
 * one that ends after early_at returns early (earlyReturn, which the master does not allow). */
static const Var VARIABLES[] = {
    {1, T_F64, 0, 1},   /* period */      {2, T_F64, 1, 1},   /* stop_at */
    {3, T_I32, 0, 1},   /* stop_after */  {4, T_I32, 1, 1},   /* count */
    {5, T_I32, 2, 1},   /* updates */     {6, T_F64, 2, 1},   /* x = t */
    {7, T_F64, 3, 1},   /* level */      {8, T_F64, 4, 1},   /* warn_from */
    {9, T_F64, 5, 1},   /* early_at */
};

static void model_start(Model *m) {
    m->f64[0] = 0.0125; m->f64[1] = 1e9; m->f64[4] = 1e9; m->f64[5] = 1e9; m->i32[0] = 0; m->i32[1] = 0; m->i32[2] = 0;
    m->next_event = 0.0;
}

static void model_outputs(Model *m) {
    m->f64[2] = m->time;
    m->f64[3] = 0.5 * m->i32[1];
}

static void count_events(Model *m) {
    if (m->next_event <= 0) m->next_event = m->f64[0];
    while (m->next_event <= m->time) { m->i32[1]++; m->next_event = m->f64[0] * (m->i32[1] + 1); }
}

static fmi3Status model_step(Model *m, fmi3Float64 t, fmi3Float64 h, fmi3Boolean *event, fmi3Boolean *terminate) {
    if (m->next_event <= 0) m->next_event = m->f64[0];
    if (t + h > m->f64[1]) {
        m->time = m->f64[1];
        *terminate = fmi3True;
    } else {
        m->time = t + h;
    }
    if (m->event_mode) *event = m->next_event <= m->time;
    else count_events(m);
    if (t + h > m->f64[5]) m->early_return = fmi3True;
    return t + h > m->f64[4] ? fmi3Warning : fmi3OK;
}

static fmi3Boolean model_update(Model *m) {
    m->i32[2]++;
    count_events(m);
    return m->i32[0] > 0 && m->i32[1] >= m->i32[0];
}
