test('lowering', executable('test_lower', 'test_lower.c',
    include_directories : inc_tests, dependencies : [mtl_compiler_dep, m_dep],
    c_args : common_defines),
  suite : 'compiler')
