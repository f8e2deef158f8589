// The test process's own scratch directory. ctest runs each TEST_CASE as its own process, many
// at once, so a fixed file name under one shared directory is a race: one case truncates what
// another is reading (the monitor's index.html, a CLI's output log). Every process gets
// <build>/tests/tmp/<executable>-<pid>, created on first use and removed when all its test
// cases passed; a failing run keeps it for a look.
#pragma once

/// The directory's path; created on the first call.
const char* bisector_test_tmp_dir();

#define BISECTOR_TEST_TMP (::bisector_test_tmp_dir())
