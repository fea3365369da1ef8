# hexapod_fix_wheel_include_dirs()
#
# The ROS 2 Jazzy wheels on PyPI ship exported CMake targets whose
# INTERFACE_INCLUDE_DIRECTORIES name folders of the machine that built them
# (/opt/python/cp3XX-cp3XX/include/python3.X and .../site-packages/numpy/_core/include).
# CMake refuses imported targets with non-existent include folders. This function
# rewrites, on the imported targets of the calling directory only (nothing on disk
# changes), each such missing folder to this build's Python (Python3_INCLUDE_DIRS)
# or NumPy (Python3_NumPy_INCLUDE_DIRS) include folder, and drops any other missing
# /opt/python folder. Folders that exist are left alone, so on a regular ROS 2
# install this does nothing.
function(hexapod_fix_wheel_include_dirs)
  get_directory_property(_targets IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_new "")
    set(_changed FALSE)
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^/opt/python/cp[0-9]+-cp[0-9]+/" AND NOT EXISTS "${_d}")
        if(_d MATCHES "numpy")
          list(APPEND _new ${Python3_NumPy_INCLUDE_DIRS})
        elseif(_d MATCHES "/include/python3")
          list(APPEND _new ${Python3_INCLUDE_DIRS})
        endif()
        set(_changed TRUE)
      else()
        list(APPEND _new "${_d}")
      endif()
    endforeach()
    if(_changed)
      list(REMOVE_DUPLICATES _new)
      set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_new}")
      message(STATUS "hexapod_msgs: ${_t}: wheel-build include dirs rewritten to '${_new}'")
    endif()
  endforeach()
endfunction()
