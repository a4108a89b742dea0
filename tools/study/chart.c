/*
 * tools/study/chart.c - the SVG and CSV chart writer (chart.h).
 *
 * Linear axes get "nice" ticks (Heckbert 1990, "Nice numbers for graph
 * labels", Graphics Gems I): a step of 1, 2 or 5 times a power of ten that
 * gives about TICKS_WANTED ticks. Logarithmic axes tick every decade.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "chart.h"

#define PANEL_W 460
#define PANEL_H 300
#define MARGIN_L 70
#define MARGIN_R 20
#define MARGIN_T 34
#define MARGIN_B 50
#define TITLE_H 36
#define TICKS_WANTED 5
#define LEGEND_ROW 15
#define LEGEND_W 130

/* Colour-blind-safe palette (Okabe & Ito 2008). */
static const char *const palette[CHART_MAX_SERIES] = {
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"};

chart_series *chart_add_series(chart_panel *p, const char *name)
{
    if (p->nseries >= CHART_MAX_SERIES) return NULL;
    chart_series *s = &p->series[p->nseries++];
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", name);
    return s;
}

void chart_add_point(chart_series *s, double x, double y)
{
    if (!s || s->n >= CHART_MAX_POINTS || !isfinite(x) || !isfinite(y)) return;
    s->x[s->n] = x;
    s->y[s->n] = y;
    s->n++;
}

/* One axis: its data range and how values map onto it. */
typedef struct axis {
    double lo, hi; /* in axis units (log10 of the value on a log axis) */
    double step;   /* tick step in axis units */
    int log;
} axis;

static double nice_number(double x, int round_it)
{
    double e = floor(log10(x)), f = x / pow(10, e), n;
    if (round_it) n = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
    else n = f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10;
    return n * pow(10, e);
}

/* The axis over the values v (x or y of every series). */
static axis axis_make(const chart_panel *p, int use_y, int log_axis)
{
    axis a = {INFINITY, -INFINITY, 1, log_axis};
    for (int i = 0; i < p->nseries; i++)
        for (int k = 0; k < p->series[i].n; k++) {
            double v = use_y ? p->series[i].y[k] : p->series[i].x[k];
            if (log_axis && !(v > 0)) continue;
            v = log_axis ? log10(v) : v;
            a.lo = fmin(a.lo, v);
            a.hi = fmax(a.hi, v);
        }
    if (!(a.lo <= a.hi)) a.lo = 0, a.hi = 1;
    if (a.hi - a.lo < 1e-12) a.lo -= 0.5, a.hi += 0.5;
    if (log_axis) {
        a.lo = floor(a.lo);
        a.hi = ceil(a.hi);
        a.step = 1;
        return a;
    }
    double range = nice_number(a.hi - a.lo, 0);
    a.step = nice_number(range / (TICKS_WANTED - 1), 1);
    a.lo = floor(a.lo / a.step) * a.step;
    a.hi = ceil(a.hi / a.step) * a.step;
    return a;
}

static double axis_map(const axis *a, double v, double from, double to)
{
    double u = a->log ? log10(v) : v;
    return from + (u - a->lo) / (a->hi - a->lo) * (to - from);
}

static void tick_label(const axis *a, double u, char *buf, size_t cap)
{
    if (a->log) snprintf(buf, cap, "1e%d", (int)lround(u));
    else snprintf(buf, cap, "%g", fabs(u) < a->step * 1e-6 ? 0.0 : u);
}

/* Escape the five XML specials. */
static void put_text(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '&': fputs("&amp;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&apos;", f); break;
        default: fputc(*s, f);
        }
    }
}

static void draw_ticks(FILE *f, const axis *ax, const axis *ay, double x0, double y0, double x1,
                       double y1)
{
    char buf[32];
    for (double u = ax->lo; u <= ax->hi + ax->step * 1e-6; u += ax->step) {
        double x = x0 + (u - ax->lo) / (ax->hi - ax->lo) * (x1 - x0);
        tick_label(ax, u, buf, sizeof buf);
        fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>\n", x, y0, x,
                y1);
        fprintf(f, "<text x='%.1f' y='%.1f' text-anchor='middle'>%s</text>\n", x, y0 + 16, buf);
    }
    for (double u = ay->lo; u <= ay->hi + ay->step * 1e-6; u += ay->step) {
        double y = y0 + (u - ay->lo) / (ay->hi - ay->lo) * (y1 - y0);
        tick_label(ay, u, buf, sizeof buf);
        fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>\n", x0, y, x1,
                y);
        fprintf(f, "<text x='%.1f' y='%.1f' text-anchor='end'>%s</text>\n", x0 - 6, y + 4, buf);
    }
}

static void draw_series(FILE *f, const chart_series *s, const axis *ax, const axis *ay,
                        const double box[4], const char *colour)
{
    fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='1.6' points='", colour);
    for (int k = 0; k < s->n; k++)
        if ((!ax->log || s->x[k] > 0) && (!ay->log || s->y[k] > 0))
            fprintf(f, "%.1f,%.1f ", axis_map(ax, s->x[k], box[0], box[2]),
                    axis_map(ay, s->y[k], box[1], box[3]));
    fputs("'/>\n", f);
    for (int k = 0; k < s->n; k++)
        if ((!ax->log || s->x[k] > 0) && (!ay->log || s->y[k] > 0))
            fprintf(f, "<circle cx='%.1f' cy='%.1f' r='2.4' fill='%s'/>\n",
                    axis_map(ax, s->x[k], box[0], box[2]), axis_map(ay, s->y[k], box[1], box[3]),
                    colour);
}

static void draw_legend(FILE *f, const chart_panel *p, double x, double y)
{
    for (int i = 0; i < p->nseries; i++) {
        double yy = y + i * LEGEND_ROW;
        fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='%s' stroke-width='2'/>",
                x, yy, x + 18, yy, palette[i]);
        fprintf(f, "<text x='%.1f' y='%.1f'>", x + 22, yy + 4);
        put_text(f, p->series[i].name);
        fputs("</text>\n", f);
    }
}

/* One panel with its top-left corner at (ox, oy). */
static void draw_panel(FILE *f, const chart_panel *p, double ox, double oy)
{
    axis ax = axis_make(p, 0, p->logx), ay = axis_make(p, 1, p->logy);
    double box[4] = {ox + MARGIN_L, oy + PANEL_H - MARGIN_B, ox + PANEL_W - MARGIN_R,
                     oy + MARGIN_T}; /* x0, y0 (bottom), x1, y1 (top) */
    fprintf(f, "<text x='%.1f' y='%.1f' text-anchor='middle' font-weight='bold'>",
            ox + PANEL_W / 2.0, oy + 20);
    put_text(f, p->title);
    fputs("</text>\n", f);
    draw_ticks(f, &ax, &ay, box[0], box[1], box[2], box[3]);
    fprintf(f, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='none' stroke='#333'/>\n",
            box[0], box[3], box[2] - box[0], box[1] - box[3]);
    for (int i = 0; i < p->nseries; i++) draw_series(f, &p->series[i], &ax, &ay, box, palette[i]);
    draw_legend(f, p, box[2] - LEGEND_W, box[3] + 14);
    fprintf(f, "<text x='%.1f' y='%.1f' text-anchor='middle'>", (box[0] + box[2]) / 2,
            box[1] + 36);
    put_text(f, p->xlabel);
    fprintf(f, "</text>\n<text transform='translate(%.1f %.1f) rotate(-90)' "
               "text-anchor='middle'>", ox + 16, (box[1] + box[3]) / 2);
    put_text(f, p->ylabel);
    fputs("</text>\n", f);
}

int chart_write_svg(const char *path, const char *title, const chart_panel *panels, int npanels,
                    int columns)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    if (columns < 1) columns = 1;
    int rows = (npanels + columns - 1) / columns;
    int w = columns * PANEL_W, h = rows * PANEL_H + TITLE_H;
    fprintf(f, "<?xml version='1.0' encoding='UTF-8'?>\n<svg xmlns='http://www.w3.org/2000/svg' "
               "width='%d' height='%d' viewBox='0 0 %d %d' font-family='sans-serif' "
               "font-size='11'>\n<rect width='100%%' height='100%%' fill='white'/>\n",
            w, h, w, h);
    fprintf(f, "<text x='%d' y='24' text-anchor='middle' font-size='15' font-weight='bold'>",
            w / 2);
    put_text(f, title);
    fputs("</text>\n", f);
    for (int i = 0; i < npanels; i++)
        draw_panel(f, &panels[i], (i % columns) * PANEL_W, TITLE_H + (i / columns) * PANEL_H);
    fputs("</svg>\n", f);
    return fclose(f) == 0 ? 0 : -1;
}

/* A CSV field, quoted (names hold commas). */
static void put_csv(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

int chart_write_csv(const char *path, const chart_panel *panels, int npanels)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs("panel,series,x_label,x,y_label,y\n", f);
    for (int i = 0; i < npanels; i++)
        for (int s = 0; s < panels[i].nseries; s++)
            for (int k = 0; k < panels[i].series[s].n; k++) {
                put_csv(f, panels[i].title);
                fputc(',', f);
                put_csv(f, panels[i].series[s].name);
                fputc(',', f);
                put_csv(f, panels[i].xlabel);
                fprintf(f, ",%.9g,", panels[i].series[s].x[k]);
                put_csv(f, panels[i].ylabel);
                fprintf(f, ",%.9g\n", panels[i].series[s].y[k]);
            }
    return fclose(f) == 0 ? 0 : -1;
}
