# Every public header compiles alone, in C and in C++.
public_headers = ['mtl/schema.h', 'mtl/error.h', 'mtl/block.h', 'mtl/color.h', 'mtl/bsdf.h', 'mtl/suggest.h', 'mtl/lang.h',
  'mtl/compiler.h']
public_headers += ['mtl/preview.h', 'mtl/texture.h', 'mtl/pattern.h', 'mtl/bssrdf.h', 'mtl/hair.h', 'mtl/hair_block.h']
foreach h : public_headers
  stem = h.underscorify()
  foreach lang : ['c', 'cpp']
    src = configure_file(input : 'alone.in', output : 'alone_' + stem + '.' + lang,
      configuration : {'HEADER' : h})
    exe = executable('alone_' + stem + '_' + lang, src,
      include_directories : [inc_lang, inc_runtime, inc_compiler])
    test('header-alone-' + stem + '-' + lang, exe, suite : 'compiler')
  endforeach
endforeach
