/*
 * json.c: the JSON entry points (wc_fit_json, wc_diagnose_json, wc_diagnose_options_json,
 * wc_string_free) from C.
 *
 *   json DATA.csv [DIAGNOSE.csv | -]
 *
 * Fits DATA.csv and diagnoses DIAGNOSE.csv (default DATA.csv; "-" skips the
 * diagnosis, which is slow under valgrind).
 * Prints each successful call's document between "begin NAME STATUS" and "end NAME"
 * lines, the model TOML it diagnoses with the same way (block "model_toml"), and one
 * line per bad call:
 *   case|NAME|STATUS|OUT|MESSAGE
 * where OUT is "null" if *json_out was reset to NULL (it is set to a non-NULL
 * sentinel before each call) and newlines in MESSAGE are written as \n. tests/c_abi.rs compares the documents with the CLI's
 * and checks each case; it also runs this under valgrind.
 */
#include <stdio.h>
#include <string.h>

#include "walkcycle.h"

/* What wc_diagnose_json gets as its model: a model file's text, not a path. */
static const char MODEL_TOML[] = "# knee viscosity raised from the thesis's value\n"
                                 "[params]\n"
                                 "b3 = 0.05\n";

static char sentinel;

static void block(const char *name, int status, char *json)
{
    printf("begin %s %d\n%s\nend %s\n", name, status, json != NULL ? json : "(null)", name);
}

/* One line per case: newlines in the message (a TOML parse error quotes the line)
 * are written as \n. */
static void report(const char *name, int status, const char *out)
{
    const char *m;
    printf("case|%s|%d|%s|", name, status, out == NULL ? "null" : "set");
    for (m = wc_last_error_message(); *m != '\0'; m++) {
        if (*m == '\n') {
            fputs("\\n", stdout);
        } else {
            putchar(*m);
        }
    }
    putchar('\n');
}

static void bad_fit(const char *name, const char *path, const char *options)
{
    char *out = &sentinel;
    int status = wc_fit_json(path, options, &out);
    report(name, status, out);
    if (out != &sentinel) {
        wc_string_free(out); /* NULL is a no-op */
    }
}

static void bad_diagnose(const char *name, const char *path, const char *toml)
{
    char *out = &sentinel;
    int status = wc_diagnose_json(path, toml, &out);
    report(name, status, out);
    if (out != &sentinel) {
        wc_string_free(out);
    }
}

static void bad_diagnose_options(const char *name, const char *path, const char *options)
{
    char *out = &sentinel;
    int status = wc_diagnose_options_json(path, options, &out);
    report(name, status, out);
    if (out != &sentinel) {
        wc_string_free(out);
    }
}

int main(int argc, char **argv)
{
    const char *data;
    const char *diagnose_data;
    char *json = NULL;
    char *again = NULL;
    int status;

    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: %s DATA.csv [DIAGNOSE.csv | -]\n", argv[0]);
        return 2;
    }
    data = argv[1];
    diagnose_data = argc > 2 ? argv[2] : data;

    /* Fits, as `walkcycle fit --json --data DATA --free b3` and `... --add knee_viscosity`. */
    status = wc_fit_json(data, "{\"free\": [\"b3\"]}", &json);
    block("fit_free_b3", status, json);
    wc_string_free(json);
    json = NULL;

    status = wc_fit_json(data, "{\"add\": [\"knee_viscosity\"]}", &json);
    block("fit_add_knee_viscosity", status, json);
    wc_string_free(json);
    json = NULL;

    /* NULL and "" options are the defaults: the same document. */
    status = wc_fit_json(data, NULL, &json);
    block("fit_default", status, json);
    status = wc_fit_json(data, "", &again);
    printf("empty_options_same|%d|%d\n", status,
           json != NULL && again != NULL && strcmp(json, again) == 0);
    wc_string_free(json);
    wc_string_free(again);
    json = NULL;

    /* A diagnosis with a model given as TOML text. */
    printf("begin model_toml 0\n%s\nend model_toml\n", MODEL_TOML);
    if (strcmp(diagnose_data, "-") != 0) {
        status = wc_diagnose_json(diagnose_data, MODEL_TOML, &json);
        block("diagnose_model_toml", status, json);
        wc_string_free(json);
        json = NULL;
        /* As `walkcycle diagnose --json --added-mass shank:1lb@ankle --anchor-toe-off`. */
        status = wc_diagnose_options_json(
            diagnose_data, "{\"added_mass\": [\"shank:1lb@ankle\"], \"anchor_toe_off\": true}",
            &json);
        block("diagnose_options", status, json);
        wc_string_free(json);
        json = NULL;
    }

    /* Bad calls: each a status, a specific message and *json_out reset to NULL. */
    bad_fit("fit_null_path", NULL, NULL);
    report("fit_null_out", wc_fit_json(data, NULL, NULL), NULL);
    bad_diagnose("diagnose_null_path", NULL, MODEL_TOML);
    report("diagnose_null_out", wc_diagnose_json(data, NULL, NULL), NULL);
    bad_fit("unknown_option_key", data, "{\"free\": [\"b3\"], \"fre\": [\"b2\"]}");
    bad_fit("bad_json", data, "{\"free\": [\"b3\"");
    bad_fit("options_not_an_object", data, "[\"b3\"]");
    bad_fit("free_not_an_array", data, "{\"free\": \"b3\"}");
    bad_fit("unknown_method", data, "{\"method\": \"newton\"}");
    bad_fit("options_bad_model_toml", data, "{\"model_toml\": \"[params]\\nb3 = -1\"}");
    bad_fit("unknown_free_param", data, "{\"free\": [\"b9\"]}");
    bad_fit("unknown_effect", data, "{\"add\": [\"warp_drive\"]}");
    bad_fit("fit_missing_file", "no/such/trial.csv", NULL);
    bad_fit("options_bad_utf8", data, "{\"free\": [\"\xff\"]}");
    bad_fit("path_bad_utf8", "trial\xfe.csv", NULL);
    bad_diagnose("diagnose_missing_file", "no/such/trial.csv", NULL);
    bad_diagnose("bad_toml", data, "[params\nb3 = 0.05\n");
    bad_diagnose("toml_unknown_param", data, "[params]\nb9 = 1.0\n");
    bad_diagnose("toml_bad_utf8", data, "[params]\nb3 = \"\xff\"\n");
    bad_diagnose_options("diagnose_fit_option", data, "{\"free\": [\"b3\"]}");
    bad_diagnose_options("diagnose_bad_added_mass", data, "{\"added_mass\": [\"arm:1kg@0.5\"]}");
    bad_diagnose_options("diagnose_options_null_path", NULL, NULL);

    /* wc_string_free(NULL) is a no-op, and a success clears the message. */
    wc_string_free(NULL);
    report("string_free_null", 0, NULL);
    status = wc_fit_json(data, "{\"fix_initial_state\": false}", &json);
    report("success_clears", status, json);
    wc_string_free(json);
    return 0;
}
