/*
 * diagnose.c: diagnose a trial (joint angles of one swing) through the C ABI.
 *
 *   diagnose [DATA.csv [MODEL.toml]]
 *
 * DATA.csv defaults to data/thesis/trial02.csv (run from the repository root).
 * MODEL.toml, if given, is read here and its text passed to wc_diagnose_json (which
 * takes the TOML itself, not a path). Prints the verdict, its message, the baseline
 * RMS error and the three best candidates, taken from the diagnosis JSON (the same
 * document as `walkcycle diagnose --json`) with a few strstr calls: a real program
 * would use a JSON parser.
 *
 *   cc -std=c99 -Wall -Wextra -pedantic -I../include diagnose.c \
 *      -L../target/release -lwalkcycle -Wl,-rpath,../target/release -o diagnose
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "walkcycle.h"

/* Significant digits of the printed numbers: 6 by default; the environment variable
 * WC_DIGITS asks for more (17 round-trips a double: the tests compare with the Rust
 * API that way). */
static int digits(void)
{
    const char *s = getenv("WC_DIGITS");
    int d = s != NULL ? atoi(s) : 0;
    return d >= 1 && d <= 17 ? d : 6;
}

#define TOP 3

/* The value after `"key": ` at or after `from`, or NULL. Keys are found as
 * `"key":`, which cannot occur inside a JSON string (its quotes would be escaped). */
static const char *value_of(const char *from, const char *key)
{
    char pattern[64];
    const char *p;
    if (from == NULL || strlen(key) + 4 > sizeof pattern) {
        return NULL;
    }
    sprintf(pattern, "\"%s\":", key);
    p = strstr(from, pattern);
    if (p == NULL) {
        return NULL;
    }
    p += strlen(pattern);
    while (*p == ' ') {
        p++;
    }
    return p;
}

static double number_at(const char *p)
{
    return p != NULL ? strtod(p, NULL) : 0.0;
}

/* Print the JSON string at `p` (which starts with its opening quote) without its
 * escapes; \uXXXX escapes of the BMP are written as UTF-8. Returns 0, or -1 if `p`
 * is not a string. */
static int print_string(const char *p)
{
    if (p == NULL || *p != '"') {
        return -1;
    }
    for (p++; *p != '\0' && *p != '"'; p++) {
        if (*p != '\\') {
            putchar(*p);
            continue;
        }
        p++;
        switch (*p) {
        case 'n':
            putchar('\n');
            break;
        case 't':
            putchar('\t');
            break;
        case 'r':
            putchar('\r');
            break;
        case 'b':
            putchar('\b');
            break;
        case 'f':
            putchar('\f');
            break;
        case 'u': {
            char hex[5] = {0};
            unsigned long c;
            if (strlen(p + 1) < 4) {
                return -1;
            }
            memcpy(hex, p + 1, 4);
            c = strtoul(hex, NULL, 16);
            p += 4;
            if (c < 0x80) {
                putchar((int)c);
            } else if (c < 0x800) {
                putchar((int)(0xC0 | (c >> 6)));
                putchar((int)(0x80 | (c & 0x3F)));
            } else {
                putchar((int)(0xE0 | (c >> 12)));
                putchar((int)(0x80 | ((c >> 6) & 0x3F)));
                putchar((int)(0x80 | (c & 0x3F)));
            }
            break;
        }
        case '\0':
            return -1;
        default: /* \" \\ \/ */
            putchar(*p);
        }
    }
    return *p == '"' ? 0 : -1;
}

/* The whole of a text file, NUL-terminated (free it), or NULL. */
static char *read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *text = NULL;
    size_t used = 0;
    size_t room = 0;
    if (f == NULL) {
        return NULL;
    }
    for (;;) {
        size_t n;
        if (room - used < 2) {
            char *bigger = realloc(text, room + 4096);
            if (bigger == NULL) {
                free(text);
                fclose(f);
                return NULL;
            }
            text = bigger;
            room += 4096;
        }
        n = fread(text + used, 1, room - used - 1, f);
        used += n;
        if (n == 0) {
            break;
        }
    }
    fclose(f);
    text[used] = '\0';
    return text;
}

int main(int argc, char **argv)
{
    const int D = digits();
    const char *data = argc > 1 ? argv[1] : "data/thesis/trial02.csv";
    char *model_toml = NULL;
    char *json = NULL;
    const char *verdict;
    const char *baseline;
    const char *candidates;
    const char *p;
    int i;
    int status = 0;

    if (argc > 3) {
        fprintf(stderr, "usage: %s [DATA.csv [MODEL.toml]]\n", argv[0]);
        return 2;
    }
    if (argc > 2) {
        model_toml = read_file(argv[2]);
        if (model_toml == NULL) {
            fprintf(stderr, "cannot read %s\n", argv[2]);
            return 1;
        }
    }

    if (wc_diagnose_json(data, model_toml, &json) != WC_OK) {
        /* json is NULL here: nothing to free. */
        fprintf(stderr, "%s\n", wc_last_error_message());
        free(model_toml);
        return 1;
    }
    free(model_toml);

    /* The document's top-level keys come in the order schema, data, baseline,
     * candidates, verdict; each search starts where the previous section starts. */
    baseline = value_of(json, "baseline");
    candidates = value_of(baseline, "candidates");
    verdict = value_of(candidates, "verdict");
    if (verdict == NULL) {
        fprintf(stderr, "unexpected diagnosis JSON:\n%s\n", json);
        wc_string_free(json);
        return 1;
    }

    printf("data: %s\n", data);
    printf("verdict: ");
    status |= print_string(value_of(verdict, "status"));
    printf("\nmessage: ");
    status |= print_string(value_of(verdict, "message"));
    /* The baseline's first "rms_deg" is its own (later ones are its worst windows'). */
    printf("\nbaseline_rms_deg: %.*g\n", D, number_at(value_of(baseline, "rms_deg")));

    /* Candidates, best (lowest delta_bic) first: each object starts with "effect". */
    p = candidates;
    for (i = 1; i <= TOP; i++) {
        const char *effect = value_of(p, "effect");
        if (effect == NULL || effect > verdict) {
            break;
        }
        printf("candidate %d: ", i);
        status |= print_string(effect);
        printf(" rms_deg=%.*g delta_bic=%.*g explained=%.*g\n",
               D, number_at(value_of(effect, "rms_deg")), D, number_at(value_of(effect, "delta_bic")),
               D, number_at(value_of(effect, "explained")));
        p = effect;
    }

    wc_string_free(json);
    if (status != 0) {
        fprintf(stderr, "unexpected diagnosis JSON\n");
        return 1;
    }
    return 0;
}
