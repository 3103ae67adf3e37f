#pragma once
// Windows as text: "0110..." (a(i) first) or the glyph letters "EHHE..."
// (E = 1, H = 0, SPEC §2).
#include <string>

#include "common/msequence.h"

namespace guidepath {

// Parses exactly `order` characters of 0/1 or E/H into a Window. Throws
// InputError naming `where` for an empty string, a foreign character (with its
// position), a wrong length, or the all-zero window (it never occurs).
Window parse_window(const std::string& text, int order, const std::string& where);

// "0x1" style hex of a window (its bit string read as a binary number),
// zero-padded to ceil(n/4) digits: window 0...01 of order 12 -> "0x001".
std::string window_hex(Window w, int order);

}  // namespace guidepath
