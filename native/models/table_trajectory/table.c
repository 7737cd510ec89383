#include "table.h"

#include "reference_table.h"

void table_evaluate(double t, double *out) {
    int i, lo = 0, hi = TABLE_KNOTS - 1;
    double s;
    if (!(table_knots[0] <= t && t < table_knots[TABLE_KNOTS - 1])) {   /* also NaN: held at rest */
        const double *held = t < table_knots[0] ? table_first : table_last;
        for (i = 0; i < TABLE_JOINTS; i++) {
            out[i] = held[i];
            out[TABLE_JOINTS + i] = 0.0;
            out[2 * TABLE_JOINTS + i] = 0.0;
        }
        return;
    }
    while (hi - lo > 1) {                       /* table_knots[lo] <= t < table_knots[hi] */
        int middle = lo + (hi - lo) / 2;
        if (table_knots[middle] <= t)
            lo = middle;
        else
            hi = middle;
    }
    s = t - table_knots[lo];
    for (i = 0; i < TABLE_JOINTS; i++) {
        const double *c = table_coefficients[i][lo];
        out[i] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
        out[TABLE_JOINTS + i] = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * (5.0 * c[5]))));
        out[2 * TABLE_JOINTS + i] = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * (20.0 * c[5])));
    }
}
