#pragma once
// 128-bit integers for modular products of 64-bit values (GCC/Clang).
namespace guidepath {
__extension__ typedef unsigned __int128 u128;
__extension__ typedef __int128 i128;
}  // namespace guidepath
