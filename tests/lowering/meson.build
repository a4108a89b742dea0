test('lowering', executable('test_lower', 'test_lower.c',
    include_directories : inc_tests, dependencies : [mtl_compiler_dep, m_dep],
    c_args : common_defines),
  suite : 'compiler')
# Pattern programs: varying stacks against constant ones, empty programs,
# CSE, dead and inactive slots, ranges, errors.
test('pattern_lowering', executable('test_pattern_lower', 'test_pattern_lower.c',
    include_directories : inc_tests, dependencies : [mtl_compiler_dep, m_dep],
    c_args : common_defines),
  suite : 'compiler')
