# cmake -P: fails if any library in LIBS has a forbidden undefined symbol.
set(forbidden
  "^(exp|log|log1p|sin|cos|tan|acos|asin|atan|atan2|pow|sqrt|cbrt|hypot|fmod)(f|l)?$"
  "^(sincos|sincosf|expm1|expm1f|exp2|exp2f|log2|log2f|log10|log10f)$"
  "^(malloc|calloc|realloc|free|posix_memalign|aligned_alloc)$"
  "^_Zn[wa]" "^_Zd[la]"                       # operator new / delete
  "^__cxa_(throw|allocate_exception|begin_catch)$")
set(bad "")
foreach(lib IN LISTS LIBS)
  execute_process(COMMAND ${NM} -u --format=posix ${lib} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "nm failed on ${lib}")
  endif()
  string(REPLACE "\n" ";" lines "${out}")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE " .*" "" sym "${line}")
    foreach(re IN LISTS forbidden)
      if(sym MATCHES "${re}")
        list(APPEND bad "${lib}: ${sym}")
      endif()
    endforeach()
  endforeach()
endforeach()
if(bad)
  list(REMOVE_DUPLICATES bad)
  string(REPLACE ";" "\n  " bad "${bad}")
  message(FATAL_ERROR "forbidden undefined symbols on the target path:\n  ${bad}")
endif()
message(STATUS "no libm, heap or exception symbols in: ${LIBS}")
