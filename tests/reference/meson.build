# tests/reference: the layering references of issue 5 (validation code, not
# the fast path; README.md here): the physical stack (position-free Monte
# Carlo of a rough dielectric coat over any block) and closure-space mixing,
# through the public API only. tools/study compiles the same sources (it is
# configured before tests/), so the list lives in one variable there too.
mtl_reference_sources = files('ref_math.c', 'ref_interface.c', 'ref_stack.c', 'ref_mix.c')
mtl_reference_lib = static_library('mtl_reference', mtl_reference_sources,
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, m_dep])
mtl_reference_dep = declare_dependency(link_with : mtl_reference_lib,
  include_directories : include_directories('.'),
  dependencies : [mtl_runtime_dep, m_dep])

test('ref-interface',
  executable('ref_interface', 'test_ref_interface.c',
    include_directories : inc_tests, dependencies : [mtl_reference_dep]),
  suite : 'statistical', timeout : 300)

ref_stack_exe = executable('ref_stack', 'test_ref_stack.c',
  include_directories : inc_tests, dependencies : [mtl_reference_dep])
foreach part : ['energy', 'identity', 'black', 'consistency', 'pdf']
  test('ref-stack-' + part, ref_stack_exe, args : [part],
    suite : 'statistical', timeout : 300)
endforeach

test('ref-mix',
  executable('ref_mix', 'test_ref_mix.c',
    include_directories : inc_tests, dependencies : [mtl_reference_dep]),
  suite : 'statistical', timeout : 300)

layering_exe = executable('test_layering', 'test_layering.c', trap_src, fit_sim_src,
  include_directories : [inc_tests, inc_fit], c_args : common_defines,
  dependencies : [mtl_reference_dep])
foreach part : ['white', 'recip', 'stack', 'trap']
  test('layering-' + part, layering_exe, args : [part], suite : 'statistical', timeout : 300)
endforeach
