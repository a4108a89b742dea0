mtl_lang_sources = files(
  'src/arena.c',
  'src/source.c',
  'src/diag.c',
  'src/lex.c',
  'src/parse.c',
)
mtl_lang_lib = library('mtl_lang', mtl_lang_sources,
  include_directories : inc_lang,
  c_args : common_defines,
  install : true)
mtl_lang_dep = declare_dependency(link_with : mtl_lang_lib,
  include_directories : inc_lang)
install_headers('include/mtl/lang.h', subdir : 'mtl')
