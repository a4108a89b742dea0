/*
 * tools/study/study_main.c - mtl_study: regenerate the charts of issue 5.
 *
 *   mtl_study [--charts LIST] [--effort X] OUT_DIR
 *
 * Every chart writes OUT_DIR/chartN.svg and OUT_DIR/chartN.csv and prints
 * its figures. README.md here says what each chart shows.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "study.h"

typedef int (*chart_fn)(const study_options *);

typedef struct chart_entry {
    int number;
    chart_fn run; /* NULL: not available yet */
    const char *what;
} chart_entry;

static const chart_entry charts[] = {
    {1, study_chart1, "white rough conductor E(mu): single scattering and compensated"},
    {2, study_chart2, "car paint: fast model vs physical stack, error against cost"},
    {3, study_chart3, "parameter-space \"over\" per blend domain vs closure-space mixing"},
    {4, study_chart4, "lobe selection strategies, with and without MIS: RMSE vs time"},
};
#define CHART_COUNT ((int)(sizeof charts / sizeof charts[0]))

static void usage(FILE *f)
{
    fputs("usage: mtl_study [--charts LIST] [--effort X] OUT_DIR\n"
          "Compute the study charts of issue 5 and write chartN.svg and chartN.csv\n"
          "into OUT_DIR (created if missing), printing each chart's figures.\n\n"
          "  --charts LIST  comma-separated chart numbers (default: all available)\n"
          "  --effort X     multiply sample counts by X (default 1; 0.1 for a quick look)\n"
          "  --help         this text\n\ncharts:\n", f);
    for (int i = 0; i < CHART_COUNT; i++)
        fprintf(f, "  %d  %s\n", charts[i].number, charts[i].what);
}

void study_path(const study_options *o, const char *name, char *buf, unsigned long cap)
{
    snprintf(buf, cap, "%s/%s", o->out_dir, name);
}

/* Which charts LIST names, as a bit mask; -1 on a bad list. */
static int parse_list(const char *s)
{
    int mask = 0;
    while (*s) {
        char *end;
        long n = strtol(s, &end, 10);
        if (end == s || n < 1 || n > CHART_COUNT) return -1;
        mask |= 1 << (n - 1);
        s = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') return -1;
    }
    return mask;
}

static int run_charts(const study_options *o, int mask)
{
    int failed = 0;
    for (int i = 0; i < CHART_COUNT; i++) {
        if (!(mask & (1 << i))) continue;
        if (!charts[i].run) {
            fprintf(stderr, "mtl_study: chart %d is not available yet\n", charts[i].number);
            failed = 1;
            continue;
        }
        printf("== chart %d: %s\n", charts[i].number, charts[i].what);
        fflush(stdout);
        if (charts[i].run(o)) failed = 1;
    }
    return failed;
}

int main(int argc, char **argv)
{
    study_options o = {.effort = 1.0};
    int mask = (1 << CHART_COUNT) - 1; /* every chart */
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--charts") && i + 1 < argc) {
            if ((mask = parse_list(argv[++i])) < 0) {
                fprintf(stderr, "mtl_study: bad chart list '%s'\n", argv[i]);
                return 2;
            }
        } else if (!strcmp(argv[i], "--effort") && i + 1 < argc) {
            o.effort = atof(argv[++i]);
            if (!(o.effort > 0)) {
                fprintf(stderr, "mtl_study: --effort needs a positive number\n");
                return 2;
            }
        } else if (argv[i][0] == '-' || o.out_dir) {
            usage(stderr);
            return 2;
        } else {
            o.out_dir = argv[i];
        }
    }
    if (!o.out_dir) {
        usage(stderr);
        return 2;
    }
    if (mkdir(o.out_dir, 0777) && errno != EEXIST) {
        fprintf(stderr, "mtl_study: cannot create %s: %s\n", o.out_dir, strerror(errno));
        return 1;
    }
    return run_charts(&o, mask);
}
