# The lang suite: arena and sources, diagnostics, lexer, parser, hostile input.
lang_tests = ['test_source', 'test_diag', 'test_lex', 'test_parse', 'test_hostile']
foreach name : lang_tests
  exe = executable(name, name + '.c',
    include_directories : inc_tests,
    dependencies : [mtl_lang_dep])
  test(name, exe, suite : 'lang', timeout : 60)
endforeach
