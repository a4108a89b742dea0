# tools/sss: mtl_sss, the walk's albedo inversion table and the subsurface
# cost/error chart (README.md here). The chart writer is tools/study's.
mtl_sss = executable('mtl_sss',
  files('sss_main.c', 'sss_util.c', 'sss_table.c', 'sss_chart.c', '../study/chart.c'),
  include_directories : include_directories('../study'),
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, m_dep, thread_dep])
