# dlcc_embed_text(SOURCE NAMESPACE SYMBOL OUT_VAR): compiles a text file into the binary as
# `extern const char* const NAMESPACE::SYMBOL`, so programs need no data files at run time
# (preset URDFs, database migrations, example jobs). OUT_VAR receives the generated .cc to add to
# a target. Re-runs CMake when the file changes.
function(dlcc_embed_text source namespace symbol out_var)
  file(READ ${source} DLCC_EMBED_TEXT)
  set(DLCC_EMBED_SOURCE ${source})
  set(DLCC_EMBED_NAMESPACE ${namespace})
  set(DLCC_EMBED_SYMBOL ${symbol})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${symbol}.cc)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/embed.cc.in ${out} @ONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${source})
  set(${out_var} ${out} PARENT_SCOPE)
endfunction()
