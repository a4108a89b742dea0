/*
 * tools/study/chart.h - a small chart writer: line charts with axes, ticks,
 * labels and a legend, several series per panel and several panels per
 * figure, written as hand-made SVG text; and the same numbers as CSV.
 * Plain data, no global state.
 */
#ifndef MTL_STUDY_CHART_H
#define MTL_STUDY_CHART_H

#define CHART_MAX_SERIES 8
#define CHART_MAX_POINTS 64
#define CHART_NAME_MAX 96

typedef struct chart_series {
    char name[CHART_NAME_MAX];
    int n;                       /* points used, [0, CHART_MAX_POINTS] */
    double x[CHART_MAX_POINTS];
    double y[CHART_MAX_POINTS];
} chart_series;

typedef struct chart_panel {
    char title[CHART_NAME_MAX];
    char xlabel[CHART_NAME_MAX], ylabel[CHART_NAME_MAX];
    int logx, logy;              /* non-zero: logarithmic axis (positive values only) */
    int nseries;
    chart_series series[CHART_MAX_SERIES];
} chart_panel;

/* A new series in p named `name`; NULL when the panel is full. */
chart_series *chart_add_series(chart_panel *p, const char *name);
/* Append (x, y) to s; ignored when s is full or a value is not finite. */
void chart_add_point(chart_series *s, double x, double y);

/* Write `npanels` panels in a grid of `columns` under the figure `title`.
 * Returns 0, or -1 when the file cannot be written. */
int chart_write_svg(const char *path, const char *title, const chart_panel *panels, int npanels,
                    int columns);

/* Write every point as a CSV row: panel,series,x_label,x,y_label,y. */
int chart_write_csv(const char *path, const chart_panel *panels, int npanels);

#endif /* MTL_STUDY_CHART_H */
