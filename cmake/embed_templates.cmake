# Writes ${OUT}: the files of templates/ as C++ string constants, so the
# binary carries its templates while they stay data in the source tree.
file(GLOB files RELATIVE ${DIR} ${DIR}/*.json)
list(SORT files)
set(body "// Generated from templates/ by cmake/embed_templates.cmake. Do not edit.\n#include \"common/templates.h\"\n\nnamespace guidepath {\n\nconst std::vector<EmbeddedTemplate>& embedded_templates() {\n  static const std::vector<EmbeddedTemplate> all = {\n")
foreach(f ${files})
  file(READ ${DIR}/${f} text)
  string(APPEND body "    {\"${f}\", R\"GPTEMPLATE(${text})GPTEMPLATE\"},\n")
endforeach()
string(APPEND body "  };\n  return all;\n}\n\n}  // namespace guidepath\n")
file(WRITE ${OUT}.tmp "${body}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
