# tools/study: mtl_study, the accuracy-against-cost charts of issue 5
# (README.md here). tools/ is configured before tests/, so the reference
# sources of tests/reference are compiled in here directly.
study_reference_sources = files(
  '../../tests/reference/ref_math.c',
  '../../tests/reference/ref_interface.c',
  '../../tests/reference/ref_stack.c',
  '../../tests/reference/ref_mix.c',
)
mtl_study = executable('mtl_study',
  files('study_main.c', 'chart.c', 'chart1.c', 'chart2.c', 'chart3.c', 'chart4.c') + study_reference_sources,
  include_directories : include_directories('../../tests/reference'),
  c_args : common_defines,
  dependencies : [mtl_compiler_dep, m_dep])
