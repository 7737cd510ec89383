/* Rows of result.csv in C (armcosim.master.result.ResultWriter): each value as Python's "%.17g" % x
 * writes it, byte for byte (tests/test_csv_rows.py compares them on millions of values).
 *
 * Python's "%.17g" costs about 0.5 us a value (and glibc's snprintf as much), a third of a native
 * run's whole process. Here a finite x with 1e-15 <= |x| < 1e21 (the values of a run, nearly all)
 * is formatted from exact integer arithmetic: x = m 2^e, its 17 significant digits
 * round_half_even(x 10^p) computed in 128 bits, then laid out as %g lays them out (fixed for decimal
 * exponents -4 to 16, else d.ddde+XX, trailing zeros dropped). Zero, NaN (always "nan", as Python
 * writes it), infinities and every other magnitude go through snprintf("%.17g"), whose output equals
 * Python's for them too. Without 128-bit integers (__SIZEOF_INT128__) every value goes through snprintf.
 * C99 with the GCC/Clang __int128 extension where present, no global state.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define DIGITS 17
#define MAX_FIELD 32            /* the longest "%.17g" field: -1.2345678901234567e-308 is 24 bytes */

#ifdef __SIZEOF_INT128__
__extension__ typedef unsigned __int128 wide;

static const uint64_t POWERS_OF_TEN[] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL, 100000000ULL, 1000000000ULL,
    10000000000ULL, 100000000000ULL, 1000000000000ULL, 10000000000000ULL, 100000000000000ULL,
    1000000000000000ULL, 10000000000000000ULL, 100000000000000000ULL};

/* floor(|x| 10^p) into *floor_value and that value rounded half to even into *rounded, exactly, for
 * |x| = m 2^e; 0 when it does not fit the 128-bit arithmetic (the caller falls back). */
static int scaled(uint64_t m, int e, int p, uint64_t *floor_value, uint64_t *rounded)
{
    wide q, remainder, half;
    int odd_tie;
    if (p >= 0) {
        if (p > 31) return 0;
        wide a = m;
        for (int i = 0; i < p; ++i) a *= 5;                 /* m 5^p < 2^53 2^72 */
        const int shift = e + p;                             /* |x| 10^p = m 5^p 2^(e + p) */
        if (shift >= 0) {
            if (shift > 60) return 0;
            q = a << shift;
            if (q >> 64) return 0;
            *floor_value = *rounded = (uint64_t)q;
            return 1;
        }
        if (-shift >= 127) return 0;
        q = a >> -shift;
        remainder = a - (q << -shift);
        half = (wide)1 << (-shift - 1);
    } else {
        if (p < -4 || e < 0 || e > 60) return 0;
        const wide a = (wide)m << e;                         /* |x| 10^p = m 2^e / 10^-p */
        const uint64_t divisor = POWERS_OF_TEN[-p];
        q = a / divisor;
        remainder = a - q * divisor;
        half = divisor / 2;
    }
    if (q >> 64) return 0;
    *floor_value = (uint64_t)q;
    odd_tie = remainder == half && (q & 1);
    *rounded = (uint64_t)q + (remainder > half || odd_tie);
    return 1;
}

/* x (finite, 1e-15 <= |x| < 1e21) as "%.17g" into out; its length, or 0 to fall back to snprintf. */
static int fast_field(double x, char *out)
{
    int exponent2;
    const double fraction = frexp(fabs(x), &exponent2);     /* |x| = fraction 2^exponent2, fraction in [0.5, 1) */
    const uint64_t m = (uint64_t)ldexp(fraction, 53);       /* exact: 53 bits */
    const int e = exponent2 - 53;
    int k = (int)floor(log10(fabs(x)));                     /* may be off by one: checked below */
    uint64_t floor_value = 0, digits = 0;
    for (int attempt = 0; attempt < 3; ++attempt) {
        if (!scaled(m, e, DIGITS - 1 - k, &floor_value, &digits)) return 0;
        if (floor_value >= POWERS_OF_TEN[DIGITS]) ++k;
        else if (floor_value < POWERS_OF_TEN[DIGITS - 1]) --k;
        else break;
    }
    if (floor_value < POWERS_OF_TEN[DIGITS - 1] || floor_value >= POWERS_OF_TEN[DIGITS]) return 0;
    if (digits == POWERS_OF_TEN[DIGITS]) {                  /* rounded up to the next power of ten */
        digits = POWERS_OF_TEN[DIGITS - 1];
        ++k;
    }
    char text[DIGITS];
    for (int i = DIGITS - 1; i >= 0; --i) {
        text[i] = (char)('0' + digits % 10);
        digits /= 10;
    }
    int length = DIGITS;                                    /* significant digits without trailing zeros */
    while (length > 1 && text[length - 1] == '0') --length;
    char *p = out;
    if (x < 0) *p++ = '-';
    if (k >= -4 && k < DIGITS) {                            /* fixed notation */
        if (k < 0) {
            *p++ = '0';
            *p++ = '.';
            for (int i = 0; i < -k - 1; ++i) *p++ = '0';
            memcpy(p, text, (size_t)length);
            p += length;
        } else {
            for (int i = 0; i <= k; ++i) *p++ = i < length ? text[i] : '0';
            if (length > k + 1) {
                *p++ = '.';
                memcpy(p, text + k + 1, (size_t)(length - k - 1));
                p += length - k - 1;
            }
        }
    } else {                                                /* d.ddde+XX */
        *p++ = text[0];
        if (length > 1) {
            *p++ = '.';
            memcpy(p, text + 1, (size_t)(length - 1));
            p += length - 1;
        }
        *p++ = 'e';
        *p++ = k < 0 ? '-' : '+';
        const int magnitude = k < 0 ? -k : k;
        if (magnitude >= 100) *p++ = (char)('0' + magnitude / 100);
        *p++ = (char)('0' + magnitude / 10 % 10);
        *p++ = (char)('0' + magnitude % 10);
    }
    return (int)(p - out);
}
#endif

/* x as "%.17g" % x writes it; returns the length written into out (at least MAX_FIELD bytes). */
static int field(double x, char *out)
{
    if (x != x) {
        memcpy(out, "nan", 3);
        return 3;
    }
#ifdef __SIZEOF_INT128__
    const double magnitude = fabs(x);
    if (magnitude >= 1e-15 && magnitude < 1e21) {
        const int length = fast_field(x, out);
        if (length > 0) return length;
    }
#endif
    return snprintf(out, MAX_FIELD, "%.17g", x);
}

/* Rows `times[r], values[r][0..width)` as CSV lines into out (capacity bytes); returns the bytes
 * written, or 0 when they would not fit (capacity >= rows (width + 1) MAX_FIELD always fits). */
size_t armcosim_csv_rows(const double *times, const double *values, long rows, long width, char *out,
                         size_t capacity)
{
    char *p = out;
    const char *end = out + capacity;
    for (long r = 0; r < rows; ++r) {
        for (long c = -1; c < width; ++c) {
            if (end - p < MAX_FIELD + 1) return 0;
            p += field(c < 0 ? times[r] : values[r * width + c], p);
            *p++ = c == width - 1 ? '\n' : ',';
        }
    }
    return (size_t)(p - out);
}
