#pragma once
// An existing run file is the record of an earlier run (a crashed one, when
// a service manager restarts the server): a new run never truncates it. By
// default it is kept under a new name, with its XDMF companion; replacing it
// takes the operator's explicit word (gouge-server --overwrite-run-file).
#include <string>

namespace gouge {

struct KeptRunFile {
    std::string run_file;  // where the earlier run file now is ("" if there was none)
    std::string xdmf;      // where its XDMF companion now is ("" if there was none)
};

// If `path` exists, renames it to the first free "STEM.N.EXT" (N = 1, 2, ...)
// beside it, never replacing a file (renameat2 RENAME_NOREPLACE, else
// link + unlink), and its XDMF companion (io/xdmf.h) to "STEM.N.xdmf", whose
// references then name the kept file. Throws std::runtime_error naming the
// paths if it cannot.
KeptRunFile keep_existing_run_file(const std::string& path);

}  // namespace gouge
