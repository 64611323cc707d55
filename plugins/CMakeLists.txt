# Every folder here holds one plugin (or a library shared by plugins) with its
# own CMakeLists.txt. The list is built from the folders, so adding a plugin is
# adding a folder. ILBERT_PLUGINS_EXCLUDE (a ;-list of folder names) leaves
# some out, e.g. to build without the OpenCV-based ones.
set(ILBERT_PLUGINS_EXCLUDE "" CACHE STRING "Plugin folders not to build")
file(GLOB plugin_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT plugin_dirs)
foreach(dir ${plugin_dirs})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt AND NOT dir IN_LIST ILBERT_PLUGINS_EXCLUDE)
    add_subdirectory(${dir})
  endif()
endforeach()
