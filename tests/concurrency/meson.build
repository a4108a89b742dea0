# tests/concurrency: one shared block on several threads (issue 7). Suite
# 'concurrency'; tests/run.sh also runs it in a ThreadSanitizer build.
test_threads_exe = executable('test_threads', 'test_threads.c',
  include_directories : inc_tests,
  c_args : common_defines,
  dependencies : [mtl_compiler_dep, thread_dep])
test('test_threads', test_threads_exe, suite : 'concurrency', timeout : 120)
