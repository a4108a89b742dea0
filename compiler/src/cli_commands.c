/*
 * compiler/src/cli_commands.c - the handlers of `mtl check`, `mtl compile`
 * and `mtl info`, and the block loader of the evaluating commands: they call
 * the compiler and block libraries, print the diagnostics to stderr and
 * results to stdout, and return the exit status.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mtl/block.h"
#include "mtl/compiler.h"

static const char *message_or(const mtl_error *err, const char *fallback)
{
    return err->message[0] ? err->message : fallback;
}

static mtl_compiler *create_compiler(const cli_args *a)
{
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.import_dirs = a->import_dirs;
    opt.import_dir_count = a->import_dir_count;
    opt.stdlib_dir = a->stdlib_dir;
    opt.warnings_as_errors = a->warnings_as_errors;
    opt.sandbox_dirs = a->sandbox_dirs;
    opt.sandbox_dir_count = a->sandbox_dir_count;
    return mtl_compiler_create(&opt);
}

/* Print the diagnostics of the last compile or check of `path` (status rc)
 * and return the exit status they imply. */
static int report(const mtl_compiler *c, int rc, const char *path, int warnings_as_errors)
{
    const mtl_diags *d = mtl_compiler_diags(c);
    mtl_diags_print(d, mtl_compiler_sources(c), stderr);
    int failed = rc != 0 || d->errors > 0 || (warnings_as_errors && d->warnings > 0);
    if (failed && d->count == 0)
        cli_input_error("%s: %s", path,
                        d->out_of_memory ? "out of memory" : "failed without a diagnostic");
    return failed ? CLI_EXIT_INPUT : CLI_EXIT_OK;
}

/* `mtl check FILE...`: check every file, even after one has failed. */
int cli_run_check(const cli_command *cmd, const cli_args *args)
{
    mtl_compiler *c = create_compiler(args);
    if (!c) return cli_input_error("out of memory");
    int status = CLI_EXIT_OK;
    for (uint32_t i = 0; i < args->file_count; i++) {
        if (i > 0) mtl_compiler_reset(c);
        int rc = mtl_compiler_check(c, args->files[i]);
        if (report(c, rc, args->files[i], args->warnings_as_errors) != CLI_EXIT_OK)
            status = CLI_EXIT_INPUT;
    }
    mtl_compiler_destroy(&c);
    return status;
}

/* A warning (or, with --Werror, an error) for a --set value that was clamped
 * to the parameter's documented range. */
static int warn_clamped(const char *assignment, const char *name, int warnings_as_errors)
{
    int id = mtl_param_find(name, (uint32_t)strlen(name));
    const char *severity = warnings_as_errors ? "error" : "warning";
    if (id < 0) {
        fprintf(stderr, "mtl: %s: --set %s: clamped to the documented range\n", severity,
                assignment);
    } else {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        fprintf(stderr, "mtl: %s: --set %s: outside the documented range [%g, %g] of '%s'; "
                        "clamped\n",
                severity, assignment, (double)info->lo, (double)info->hi, name);
    }
    return warnings_as_errors ? CLI_EXIT_INPUT : CLI_EXIT_OK;
}

/* Apply one `NAME=VALUE` (already checked to contain '=' after a name). */
static int apply_set(const char *assignment, int warnings_as_errors, mtl_block *b)
{
    const char *eq = strchr(assignment, '=');
    char *name = strndup(assignment, (size_t)(eq - assignment));
    if (!name) return cli_input_error("out of memory");
    mtl_error err = {{0}};
    int clamped = 0;
    int status = CLI_EXIT_OK;
    if (mtl_block_set_param(b, name, eq + 1, &clamped, &err) != 0)
        status = cli_input_error("--set %s: %s", assignment, message_or(&err, "invalid value"));
    else if (clamped)
        status = warn_clamped(assignment, name, warnings_as_errors);
    free(name);
    return status;
}

static int apply_sets(const cli_args *args, mtl_block *b)
{
    for (uint32_t i = 0; i < args->set_count; i++) {
        int status = apply_set(args->sets[i], args->warnings_as_errors, b);
        if (status != CLI_EXIT_OK) return status;
    }
    return CLI_EXIT_OK;
}

static int print_json(const mtl_block *b)
{
    char *json = mtl_block_to_json(b);
    if (!json) return cli_input_error("out of memory");
    size_t n = strlen(json);
    fputs(json, stdout);
    if (n == 0 || json[n - 1] != '\n') fputc('\n', stdout);
    free(json);
    return CLI_EXIT_OK;
}

/* Write the block where the options say: the -o file, then JSON on stdout
 * when --json was given or there is no -o. */
static int emit(const cli_args *args, const mtl_block *b)
{
    if (args->output) {
        mtl_error err = {{0}};
        if (mtl_block_write_file(b, args->output, &err) != 0)
            return cli_input_error("%s", message_or(&err, "cannot write the output file"));
    }
    if (args->json || !args->output) return print_json(b);
    return CLI_EXIT_OK;
}

/* `mtl compile FILE`: compile, apply --set in order, then write. Nothing is
 * written when any step fails. */
int cli_run_compile(const cli_command *cmd, const cli_args *args)
{
    mtl_compiler *c = create_compiler(args);
    if (!c) return cli_input_error("out of memory");
    mtl_block block;
    mtl_block_init(&block);
    const char *path = args->files[0];
    int rc = mtl_compiler_compile(c, path, args->surface, &block);
    int status = report(c, rc, path, args->warnings_as_errors);
    mtl_compiler_destroy(&c);
    if (status == CLI_EXIT_OK) status = apply_sets(args, &block);
    if (status == CLI_EXIT_OK) status = emit(args, &block);
    return status;
}

static int has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

/* Load the block of `path` (read a .mtlb, compile anything else), then apply
 * --set in order; see cli.h. */
int cli_load_block(const cli_args *args, const char *path, mtl_block *out)
{
    return cli_load_block_keep(args, path, out, NULL);
}

/* As cli_load_block, handing the compiler over in *keep when asked; see cli.h. */
int cli_load_block_keep(const cli_args *args, const char *path, mtl_block *out,
                        mtl_compiler **keep)
{
    mtl_block_init(out);
    if (keep) *keep = NULL;
    if (has_suffix(path, ".mtlb")) {
        mtl_error err = {{0}};
        if (mtl_block_read_file(path, out, &err) != 0)
            return cli_input_error("%s", message_or(&err, "cannot read the block file"));
        if (cli_sandbox_check_block(args, path, out) != CLI_EXIT_OK) return CLI_EXIT_INPUT;
        return apply_sets(args, out);
    }
    mtl_compiler *c = create_compiler(args);
    if (!c) return cli_input_error("out of memory");
    int rc = mtl_compiler_compile(c, path, args->surface, out);
    int status = report(c, rc, path, args->warnings_as_errors);
    if (status == CLI_EXIT_OK) status = apply_sets(args, out);
    if (status == CLI_EXIT_OK && keep) *keep = c;
    else mtl_compiler_destroy(&c);
    return status;
}

/* `mtl info FILE.mtlb`: read, validate and print a block file. */
int cli_run_info(const cli_command *cmd, const cli_args *args)
{
    mtl_block block;
    mtl_error err = {{0}};
    if (mtl_block_read_file(args->files[0], &block, &err) != 0)
        return cli_input_error("%s", message_or(&err, "cannot read the block file"));
    return print_json(&block);
}
