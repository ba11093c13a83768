# facetoon_serve: the web studio behind `facetoon serve` (cli/serve/*.c)
# with the page's files (web/) generated into a C array at build time.
set(FT_WEB_FILES index.html studio.css studio.js)
set(FT_WEB_DEPS "")
foreach(f ${FT_WEB_FILES})
  list(APPEND FT_WEB_DEPS ${CMAKE_SOURCE_DIR}/web/${f})
endforeach()
set(FT_WEB_C ${CMAKE_BINARY_DIR}/generated/serve_assets_data.c)
add_custom_command(OUTPUT ${FT_WEB_C}
  COMMAND ${CMAKE_COMMAND} -DOUT=${FT_WEB_C} -DDIR=${CMAKE_SOURCE_DIR}/web
          "-DFILES=${FT_WEB_FILES}" -P ${CMAKE_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${FT_WEB_DEPS} ${CMAKE_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding the studio page (web/)" VERBATIM)
file(GLOB FT_SERVE_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/serve/*.c)
add_library(facetoon_serve STATIC ${FT_SERVE_SRC} ${FT_WEB_C})
target_include_directories(facetoon_serve PUBLIC ${CMAKE_SOURCE_DIR}/cli/serve
                           PRIVATE ${CMAKE_SOURCE_DIR}/src)
# libmicrohttpd is in the module facetoon-http.so (mhd_api.h): only its header
target_include_directories(facetoon_serve SYSTEM PRIVATE ${MHD_INCLUDE_DIRS})
target_link_libraries(facetoon_serve PUBLIC facetoon_static PkgConfig::CJSON
                      Threads::Threads)
add_dependencies(facetoon_serve facetoon_http)
