function(wetsilo_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
    -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast
    -Woverloaded-virtual -Wdouble-promotion)
  if(WETSILO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(WETSILO_SANITIZE)
  add_compile_options(-fsanitize=${WETSILO_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${WETSILO_SANITIZE})
endif()
