# Writes OUT, a C++ source defining exc::view::kPageHtml as the text of IN (page.html), so that
# exc-view carries its page: a station without internet, or without the source tree, serves it.
# cmake -DIN=page.html -DOUT=page_html.cpp -P embed_page.cmake
file(READ "${IN}" content)
string(FIND "${content}" ")EXCPAGE\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw string's end marker )EXCPAGE\"")
endif()
file(WRITE "${OUT}.tmp" "// Generated from page.html by embed_page.cmake: edit page.html instead.\n"
                        "#include \"page.hpp\"\n\nnamespace exc::view {\n\n"
                        "const char* const kPageHtml = R\"EXCPAGE(${content})EXCPAGE\";\n\n"
                        "}  // namespace exc::view\n")
file(RENAME "${OUT}.tmp" "${OUT}")
