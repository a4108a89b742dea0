inc_tests = include_directories('.')
subdir('lang')
subdir('runtime')
subdir('compiler')
