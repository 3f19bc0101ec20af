// nmc/format.h — the public header of nmc::format: status codes, the checked
// byte reader and writer, and the .nmc container (header, table of contents,
// chunks, checksums). Safe on untrusted input: every read is bounds-checked by
// bytes remaining, every count is checked before anything is allocated.
#pragma once

#include "nmc/format/status.h"
#include "nmc/format/byte_io.h"
#include "nmc/format/container.h"
