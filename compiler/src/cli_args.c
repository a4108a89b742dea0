/*
 * compiler/src/cli_args.c - the command line of `mtl`: the option table,
 * parsing (`--name VALUE`, `--name=VALUE`, `-o VALUE`, `-oVALUE`, `--` ends
 * the options; options and operands in any order), usage errors with
 * did-you-mean suggestions, and the per-command help text.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "mtl/suggest.h"

/* One row of CLI_OPTION_LIST in data form. */
typedef struct cli_option {
    cli_option_id id;
    const char *long_name;  /* without the leading "--" */
    char short_name;        /* letter after '-', or 0 */
    const char *value_name; /* NULL: a flag without a value */
    const char *help;
} cli_option;

static const cli_option option_table[CLI_OPT_COUNT] = {
#define CLI_X_(id, long_name, short_name, value_name, help) \
    {CLI_OPT_##id, long_name, short_name, value_name, help},
    CLI_OPTION_LIST(CLI_X_)
#undef CLI_X_
};

/* Width of the option column in help text. */
#define HELP_OPTION_COLUMN 26

/* The parser's position in argv. */
typedef struct parser {
    const cli_command *cmd;
    int argc;
    char **argv;
    int next; /* index of the next unread argument */
    cli_args *out;
} parser;

static void print_hint(const cli_command *cmd)
{
    if (cmd)
        fprintf(stderr, "Try 'mtl %s --help'.\n", cmd->name);
    else
        fputs("Try 'mtl --help'.\n", stderr);
}

/* Print "mtl: error: <message>" and the help hint; returns CLI_EXIT_USAGE. */
int cli_usage_error(const cli_command *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("mtl: error: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    print_hint(cmd);
    return CLI_EXIT_USAGE;
}

/* Print "mtl: error: <message>"; returns CLI_EXIT_INPUT. */
int cli_input_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("mtl: error: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return CLI_EXIT_INPUT;
}


/* Edit distance of two option or command names (mtl_edit_distance), SIZE_MAX
 * for names too long to compare. */
size_t cli_edit_distance(const char *a, const char *b)
{
    uint32_t d = mtl_edit_distance(a, (uint32_t)strlen(a), b, (uint32_t)strlen(b));
    return d == UINT32_MAX ? SIZE_MAX : d;
}

/* Close: at most two edits, and no more than half the candidate's length
 * (so that "x" is not "corrected" to "o"). */
int cli_is_close(const char *typed, const char *candidate)
{
    size_t d = cli_edit_distance(typed, candidate);
    return d <= 2 && 2 * d <= strlen(candidate);
}

static int accepts(const cli_command *cmd, const cli_option *o)
{
    return (cmd->options & CLI_OPT_BIT(o->id)) != 0;
}

/* The accepted option whose long name is nearest to `typed`, or NULL. */
static const cli_option *suggest_option(const cli_command *cmd, const char *typed)
{
    const cli_option *best = NULL;
    size_t best_distance = SIZE_MAX;
    for (int i = 0; i < CLI_OPT_COUNT; i++) {
        const cli_option *o = &option_table[i];
        if (!accepts(cmd, o) || !cli_is_close(typed, o->long_name)) continue;
        size_t d = cli_edit_distance(typed, o->long_name);
        if (d < best_distance) best = o, best_distance = d;
    }
    return best;
}

/* `spelled` is the option as typed; `bare` is its name without dashes. */
static int unknown_option(const cli_command *cmd, const char *spelled, const char *bare)
{
    const cli_option *near = bare[0] ? suggest_option(cmd, bare) : NULL;
    if (near)
        return cli_usage_error(cmd, "unknown option '%s'; did you mean '--%s'?", spelled,
                               near->long_name);
    return cli_usage_error(cmd, "unknown option '%s'", spelled);
}

static const cli_option *find_long(const char *name, size_t len)
{
    for (int i = 0; i < CLI_OPT_COUNT; i++) {
        const char *n = option_table[i].long_name;
        if (strlen(n) == len && strncmp(n, name, len) == 0) return &option_table[i];
    }
    return NULL;
}

static const cli_option *find_short(char letter)
{
    for (int i = 0; i < CLI_OPT_COUNT; i++)
        if (letter && option_table[i].short_name == letter) return &option_table[i];
    return NULL;
}

static int check_set(const cli_command *cmd, const char *value)
{
    const char *eq = strchr(value, '=');
    if (!eq || eq == value)
        return cli_usage_error(cmd, "--set expects NAME=VALUE, got '%s'", value);
    return CLI_EXIT_OK;
}

static int is_folder(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* Store an option's effect in the parsed arguments. */
static int apply(parser *p, const cli_option *o, const char *value)
{
    cli_args *a = p->out;
    if (value) a->value[o->id] = value;
    switch (o->id) {
    case CLI_OPT_HELP: a->help = 1; break;
    case CLI_OPT_SURFACE: a->surface = value; break;
    case CLI_OPT_OUTPUT: a->output = value; break;
    case CLI_OPT_JSON: a->json = 1; break;
    case CLI_OPT_INCLUDE: a->import_dirs[a->import_dir_count++] = value; break;
    case CLI_OPT_STDLIB: a->stdlib_dir = value; break;
    case CLI_OPT_SET:
        if (check_set(p->cmd, value) != CLI_EXIT_OK) return CLI_EXIT_USAGE;
        a->sets[a->set_count++] = value;
        break;
    case CLI_OPT_WERROR: a->warnings_as_errors = 1; break;
    case CLI_OPT_SANDBOX:
        if (!is_folder(value))
            return cli_usage_error(p->cmd, "--sandbox '%s' is not a folder", value);
        a->sandbox_dirs[a->sandbox_dir_count++] = value;
        break;
    case CLI_OPT_WO:
    case CLI_OPT_WI:
    case CLI_OPT_MU:
    case CLI_OPT_SAMPLES:
    case CLI_OPT_SEED:
    case CLI_OPT_ESTIMATOR:
    case CLI_OPT_REPEAT:
    case CLI_OPT_FILTER:
    case CLI_OPT_UV: break; /* read from a->value by the command */
    case CLI_OPT_EXR:
    case CLI_OPT_SIZE:
    case CLI_OPT_SPP:
    case CLI_OPT_ENV:
    case CLI_OPT_SCENE:
    case CLI_OPT_THREADS:
    case CLI_OPT_VIEW:
    case CLI_OPT_AOV:
    case CLI_OPT_MAX_DEPTH:
    case CLI_OPT_SUBSURFACE:
    case CLI_OPT_SHADOWS: break; /* read from a->value by `mtl preview` */
    case CLI_OPT_COUNT: break;
    }
    return CLI_EXIT_OK;
}

/* Take the option's value: `attached` (after '=' or the short letter), else
 * the next argument. A flag must not have one. */
static int take(parser *p, const cli_option *o, const char *spelled, const char *attached)
{
    if (!accepts(p->cmd, o))
        return cli_usage_error(p->cmd, "option '%s' does not apply to 'mtl %s'", spelled,
                               p->cmd->name);
    if (!o->value_name) {
        if (attached)
            return cli_usage_error(p->cmd, "option '%s' takes no value", spelled);
        return apply(p, o, NULL);
    }
    if (!attached) {
        if (p->next >= p->argc)
            return cli_usage_error(p->cmd, "option '%s' needs a value (%s)", spelled,
                                   o->value_name);
        attached = p->argv[p->next++];
    }
    return apply(p, o, attached);
}

/* `--name`, `--name VALUE` or `--name=VALUE`. */
static int parse_long(parser *p, const char *arg)
{
    const char *name = arg + 2;
    const char *eq = strchr(name, '=');
    size_t len = eq ? (size_t)(eq - name) : strlen(name);
    char spelled[MTL_SUGGEST_NAME_MAX + 3];
    snprintf(spelled, sizeof spelled, "--%.*s", (int)len, name);
    const cli_option *o = find_long(name, len);
    if (!o) return unknown_option(p->cmd, spelled, spelled + 2);
    return take(p, o, spelled, eq ? eq + 1 : NULL);
}

/* `-x`, `-x VALUE` or `-xVALUE`; `-name` is taken as a mistyped `--name`. */
static int parse_short(parser *p, const char *arg)
{
    const cli_option *o = find_short(arg[1]);
    if (!o || (!o->value_name && arg[2]))
        return unknown_option(p->cmd, arg, arg[2] ? arg + 1 : "");
    char spelled[3] = {'-', arg[1], 0};
    return take(p, o, spelled, arg[2] ? arg + 2 : NULL);
}

static int check_operands(const cli_command *cmd, const cli_args *a)
{
    if (a->file_count < cmd->min_operands)
        return cli_usage_error(cmd, "'mtl %s' needs %s%s", cmd->name,
                               cmd->min_operands > 1 ? "several " : "a ", cmd->operand);
    if (cmd->max_operands && a->file_count > cmd->max_operands)
        return cli_usage_error(cmd, "'mtl %s' takes %s %s, got %u", cmd->name,
                               cmd->max_operands == 1 ? "one" : "fewer", cmd->operand,
                               a->file_count);
    return CLI_EXIT_OK;
}

static int alloc_args(cli_args *a, int argc)
{
    size_t n = argc > 0 ? (size_t)argc : 1;
    a->files = calloc(n, sizeof *a->files);
    a->import_dirs = calloc(n, sizeof *a->import_dirs);
    a->sets = calloc(n, sizeof *a->sets);
    a->sandbox_dirs = calloc(n, sizeof *a->sandbox_dirs);
    return a->files && a->import_dirs && a->sets && a->sandbox_dirs ? 0 : -1;
}

/* Parse argv[first..argc) for `cmd`; see cli.h. */
int cli_args_parse(const cli_command *cmd, int argc, char **argv, int first, cli_args *out)
{
    memset(out, 0, sizeof *out);
    out->argc = argc;
    out->argv = argv;
    if (alloc_args(out, argc) != 0) return cli_input_error("out of memory");
    parser p = {cmd, argc, argv, first, out};
    int options_done = 0;
    while (p.next < argc && !out->help) {
        const char *arg = argv[p.next++];
        int rc = CLI_EXIT_OK;
        if (options_done || arg[0] != '-' || arg[1] == 0)
            out->files[out->file_count++] = arg;
        else if (strcmp(arg, "--") == 0)
            options_done = 1;
        else if (arg[1] == '-')
            rc = parse_long(&p, arg);
        else
            rc = parse_short(&p, arg);
        if (rc != CLI_EXIT_OK) return rc;
    }
    return out->help ? CLI_EXIT_OK : check_operands(cmd, out);
}

/* Free the arrays of *a and zero it. */
void cli_args_free(cli_args *a)
{
    free(a->files);
    free(a->import_dirs);
    free(a->sets);
    free(a->sandbox_dirs);
    memset(a, 0, sizeof *a);
}

static void print_option(const cli_option *o, FILE *out)
{
    char left[96];
    int n = o->short_name ? snprintf(left, sizeof left, "-%c, --%s", o->short_name, o->long_name)
                          : snprintf(left, sizeof left, "    --%s", o->long_name);
    if (o->value_name && n > 0 && (size_t)n < sizeof left)
        snprintf(left + n, sizeof left - (size_t)n, " %s", o->value_name);
    if (strlen(left) + 2 >= HELP_OPTION_COLUMN)
        fprintf(out, "  %s\n  %*s%s\n", left, HELP_OPTION_COLUMN - 2, "", o->help);
    else
        fprintf(out, "  %-*s%s\n", HELP_OPTION_COLUMN - 2, left, o->help);
}

/* Print the usage text of `cmd`: synopsis, description, its options. */
void cli_print_command_help(const cli_command *cmd, FILE *out)
{
    fprintf(out, "Usage: mtl %s %s\n\n%s\n", cmd->name, cmd->synopsis, cmd->description);
    fputs("\nOptions:\n", out);
    for (int i = 0; i < CLI_OPT_COUNT; i++)
        if (accepts(cmd, &option_table[i])) print_option(&option_table[i], out);
    fputs("\nExit status: 0 success, 1 bad input (errors in a file, an unreadable or\n"
          "invalid file), 2 bad usage (unknown command or option, missing argument).\n",
          out);
}
