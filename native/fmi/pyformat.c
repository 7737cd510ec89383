/* Python's float repr in C99: the shortest round-tripping digits (as CPython's 'r' format finds
 * them), laid out as CPython does: positional when the decimal exponent is in [-4, 16), else
 * scientific with a signed two-digit exponent. */
#include "pyformat.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void text_append(char *out, size_t size, const char *format, ...) {
    size_t used = strlen(out);
    va_list args;
    if (used + 1 >= size) return;
    va_start(args, format);
    vsnprintf(out + used, size - used, format, args);
    va_end(args);
}

void py_repr(double x, char *out, size_t size) {
    char buffer[40], digits[24];
    int precision, exponent, count = 0, i;
    const char *p;
    char *end;
    if (isnan(x)) { snprintf(out, size, "nan"); return; }
    if (isinf(x)) { snprintf(out, size, x > 0 ? "inf" : "-inf"); return; }
    if (x == 0.0) { snprintf(out, size, signbit(x) ? "-0.0" : "0.0"); return; }
    for (precision = 1; precision <= 17; precision++) {
        snprintf(buffer, sizeof buffer, "%.*e", precision - 1, x);
        if (strtod(buffer, NULL) == x) break;
    }
    /* buffer: [-]d[.ddd]e(+|-)XX */
    p = buffer;
    if (*p == '-') p++;
    for (; *p && *p != 'e'; p++)
        if (*p != '.') digits[count++] = *p;
    while (count > 1 && digits[count - 1] == '0') count--;     /* "%.*e" pads with zeros */
    digits[count] = '\0';
    exponent = (int)strtol(p + 1, &end, 10);
    out[0] = '\0';
    if (x < 0) text_append(out, size, "-");
    if (exponent >= -4 && exponent < 16) {
        if (exponent < 0) {
            text_append(out, size, "0.");
            for (i = -1; i > exponent; i--) text_append(out, size, "0");
            text_append(out, size, "%s", digits);
        } else if (count > exponent + 1) {
            text_append(out, size, "%.*s.%s", exponent + 1, digits, digits + exponent + 1);
        } else {
            text_append(out, size, "%s", digits);
            for (i = count; i < exponent + 1; i++) text_append(out, size, "0");
            text_append(out, size, ".0");
        }
    } else {
        text_append(out, size, "%c", digits[0]);
        if (count > 1) text_append(out, size, ".%s", digits + 1);
        text_append(out, size, "e%c%02d", exponent < 0 ? '-' : '+', exponent < 0 ? -exponent : exponent);
    }
}

void py_repr_sequence(const double *values, size_t count, int tuple, char *out, size_t size) {
    char number[40];
    size_t i;
    out[0] = '\0';
    text_append(out, size, tuple ? "(" : "[");
    for (i = 0; i < count; i++) {
        py_repr(values[i], number, sizeof number);
        text_append(out, size, i ? ", %s" : "%s", number);
    }
    if (tuple && count == 1) text_append(out, size, ",");
    text_append(out, size, tuple ? ")" : "]");
}
