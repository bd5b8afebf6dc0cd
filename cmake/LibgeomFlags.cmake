# Build flags, attached per target through the libgeom_flags interface
# target (never globally), so that consumers of the installed package do not
# inherit them.
add_library(libgeom_flags INTERFACE)
target_compile_options(libgeom_flags INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
if(LIBGEOM_SANITIZE)
  target_compile_options(libgeom_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(libgeom_flags INTERFACE -fsanitize=address,undefined)
endif()

# Private helper: apply the project flags to a target.
function(libgeom_use_flags target)
  target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:libgeom_flags>)
endfunction()
