#pragma once
// A PLY file checked against the format before Assimp reads it.
//
// Assimp 5.2's PLY reader takes much that it then mishandles: it never returns on a header without
// end_header, allocates for an element count before reading a value, and writes past the arrays it
// sized from one element when a damaged header names an element twice (libFuzzer found the heap
// corrupted after such files). So a PLY file is read here first, header and body, as the format
// defines it (paulbourke.net/dataformats/ply): Assimp only sees files it can read to the end.
#include <filesystem>

namespace loupe {

// Throws loupe::Error saying what is wrong (the header line or the element entry) unless FILE is:
//   ply / format ascii|binary_little_endian|binary_big_endian 1.0 / then comment, obj_info,
//   element NAME COUNT, property TYPE NAME, property list COUNT_TYPE ITEM_TYPE NAME / end_header
// with names of letters, digits and _ - . that begin with a letter or _, every property inside an
// element, no element or property of an element named twice, and a
// body that holds every entry the header declares: each value a number of its type (integral for
// integer types), each list's count a whole number >= 0, an ASCII entry on a line of its own.
// Bytes after the last entry are allowed (a trailing newline, say).
void check_ply_file(const std::filesystem::path& file);

}  // namespace loupe
