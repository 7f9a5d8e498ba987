# Turns a web page into a C++ source holding its text, so loopmapd serves it
# with no files beside the binary.
#
# cmake -DINPUT=page.html -DOUTPUT=page.cc -DNAME=kAuditPage -P embed_page.cmake
file(READ ${INPUT} _hex HEX)
string(LENGTH "${_hex}" _hex_len)
math(EXPR _size "${_hex_len} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," _bytes "${_hex}")
file(WRITE ${OUTPUT} "// Generated from ${INPUT} by embed_page.cmake; do not edit.\n"
  "#include \"server/web/embedded_page.h\"\n\nnamespace loopmap {\n\n"
  "namespace {\nconstexpr char kBytes[] = {${_bytes}'\\0'};\n}  // namespace\n\n"
  "const absl::string_view ${NAME}(kBytes, ${_size});\n\n}  // namespace loopmap\n")
