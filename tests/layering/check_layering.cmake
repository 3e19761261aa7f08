# The layering rules of src/: which folder may include which, and the check that enforces them.
#
#   cmake -DSRC=<repository>/src -P tests/layering/check_layering.cmake
#
# Reads every source file (.h, .hpp, .inl, .cpp, .cc) under src/vct/<folder>/ and src/apps/ and fails,
# naming the file, the line and the include, when a file includes "vct/<other>/…" (or <vct/<other>/…>)
# and its folder's row below does not allow <other>. A folder may always include itself. It also
# fails on a relative include that leaves its folder ("../…", which would hide the folder), on a
# folder of src/vct/ without a row, and on an include of a folder that does not exist.
#
# The table below is the one place the rules are written. docs/architecture.md ("Layering") shows
# it; the check compares that page's table with this one when the page exists (-DDOC=<path>,
# default <SRC>/../docs/architecture.md; -DDOC= with an empty value skips it).
#
# Plain CMake (no Python): CI runs it as the CTest test Layering.IncludesFollowTheTable (label unit).

cmake_minimum_required(VERSION 3.25)

# layer(<folder> <folders it may include besides itself>…), in pipeline order. <folder> is src/vct/<folder>/,
# except `apps`, which is src/apps/ (the command line).
set(FOLDERS "")
macro(layer folder)
  list(APPEND FOLDERS ${folder})
  set(MAY_INCLUDE_${folder} ${ARGN})
endmacro()

layer(core)
layer(image     core)
layer(scene     core image)
layer(voxelize  core image scene)
# octree <-> filter: the whole builds (buildOctree, buildSceneOctree, buildDynamicOctree, in
# octree/build.cpp and octree/dynamic.cpp) end with filterOctree, and filter/mipmap.h takes an Octree.
layer(octree    core image scene voxelize filter)
layer(filter    core image scene voxelize octree)
layer(cone      core image scene voxelize octree)
# inject/ and reference/ include render/ for the ray queries (ray_scene.h), the lights (lights.h),
# the camera and the direct light (camera.h, direct.h). Planned (the GPU backend issue): those move
# out of render/ into a folder of their own, and these two rows name it instead of render.
layer(inject    core image scene voxelize octree render)
layer(reference core image scene render)
layer(render    core image scene voxelize octree filter inject cone reference)
layer(apps      core image scene voxelize octree filter inject cone reference render)

# ---------------------------------------------------------------------------------------------

if(NOT DEFINED SRC OR NOT IS_DIRECTORY "${SRC}/vct")
  message(FATAL_ERROR "check_layering: pass -DSRC=<repository>/src (got '${SRC}')")
endif()
get_filename_component(SRC "${SRC}" ABSOLUTE)
get_filename_component(ROOT "${SRC}/.." ABSOLUTE)
if(NOT DEFINED DOC)
  set(DOC "${ROOT}/docs/architecture.md")
  if(NOT EXISTS "${DOC}")
    set(DOC "")
  endif()
endif()

set(problems "")
macro(problem text)
  string(APPEND problems "  ${text}\n")
endmacro()

# The table itself: every allowed folder has a row; every folder of src/vct/ has one.
foreach(folder IN LISTS FOLDERS)
  foreach(other IN LISTS MAY_INCLUDE_${folder})
    if(NOT other IN_LIST FOLDERS)
      problem("the table: ${folder}/ may include '${other}/', which has no row")
    endif()
  endforeach()
endforeach()
file(GLOB entries LIST_DIRECTORIES true RELATIVE "${SRC}/vct" "${SRC}/vct/*")
foreach(entry IN LISTS entries)
  if(IS_DIRECTORY "${SRC}/vct/${entry}" AND NOT entry IN_LIST FOLDERS)
    problem("src/vct/${entry}/ has no row in the table of tests/layering/check_layering.cmake: add one")
  endif()
endforeach()

# The includes.
set(files_checked 0)
set(includes_checked 0)
foreach(folder IN LISTS FOLDERS)
  if(folder STREQUAL "apps")
    set(dir "${SRC}/apps")
  else()
    set(dir "${SRC}/vct/${folder}")
  endif()
  if(NOT IS_DIRECTORY "${dir}")
    problem("the table has a row for ${folder}/, but ${dir} does not exist")
    continue()
  endif()
  file(GLOB_RECURSE sources LIST_DIRECTORIES false
       "${dir}/*.h" "${dir}/*.hpp" "${dir}/*.inl" "${dir}/*.cpp" "${dir}/*.cc")
  list(SORT sources)
  set(allowed ${folder} ${MAY_INCLUDE_${folder}})
  list(JOIN MAY_INCLUDE_${folder} ", " allowed_text)
  if(allowed_text STREQUAL "")
    set(allowed_text "nothing else")
  endif()
  foreach(path IN LISTS sources)
    math(EXPR files_checked "${files_checked} + 1")
    file(RELATIVE_PATH shown "${ROOT}" "${path}")
    file(READ "${path}" text)
    # One list element per line: take out what CMake lists treat specially (; [ ] \) first.
    string(REGEX REPLACE "[][;\\\\\r]" "_" text "${text}")
    string(REPLACE "\n" ";" lines "${text}")
    set(n 0)
    foreach(line IN LISTS lines)
      math(EXPR n "${n} + 1")
      if(NOT line MATCHES "^[ \t]*#[ \t]*include[ \t]*([\"<])([^\">]*)[\">]")
        continue()
      endif()
      set(quote "${CMAKE_MATCH_1}")
      set(target "${CMAKE_MATCH_2}")
      string(STRIP "${line}" directive)
      if(target MATCHES "^vct/([^/]+)/")
        set(other "${CMAKE_MATCH_1}")
        math(EXPR includes_checked "${includes_checked} + 1")
        if(NOT other IN_LIST FOLDERS)
          problem("${shown}:${n}: ${directive}: there is no folder src/vct/${other}/ in the table")
        elseif(NOT other IN_LIST allowed)
          problem("${shown}:${n}: ${directive}: ${folder}/ may not include ${other}/ (${folder}/ may include: ${allowed_text})")
        endif()
      elseif(quote STREQUAL "\"" AND target MATCHES "(^|/)\\.\\.(/|$)")
        problem("${shown}:${n}: ${directive}: a relative include out of the folder; write \"vct/<folder>/…\"")
      endif()
    endforeach()
  endforeach()
endforeach()

# The page's copy of the table: the rows of the section "Layering", `folder/` | `a/`, `b/`, ….
if(NOT DOC STREQUAL "")
  if(NOT EXISTS "${DOC}")
    problem("${DOC} does not exist (pass -DDOC= to skip comparing its table)")
  else()
    file(RELATIVE_PATH doc_shown "${ROOT}" "${DOC}")
    file(READ "${DOC}" text)
    string(REGEX REPLACE "[][;\\\\\r]" "_" text "${text}")
    string(REPLACE "\n" ";" lines "${text}")
    set(in_section FALSE)
    set(rows "")
    foreach(line IN LISTS lines)
      if(line MATCHES "^#+ ")
        if(line MATCHES "^#+ .*Layering")
          set(in_section TRUE)
        else()
          set(in_section FALSE)
        endif()
        continue()
      endif()
      if(NOT in_section OR NOT line MATCHES "^\\| *`([a-z_]+)/` *\\|([^|]*)\\|")
        continue()
      endif()
      set(folder "${CMAKE_MATCH_1}")
      string(REGEX MATCHALL "`[a-z_]+/`" cells "${CMAKE_MATCH_2}")
      set(listed "")
      foreach(cell IN LISTS cells)
        string(REGEX REPLACE "^`([a-z_]+)/`$" "\\1" cell "${cell}")
        list(APPEND listed ${cell})
      endforeach()
      list(APPEND rows ${folder})
      set(expected ${MAY_INCLUDE_${folder}})
      list(SORT listed)
      list(SORT expected)
      if(NOT folder IN_LIST FOLDERS)
        problem("${doc_shown}: the layering table has a row for ${folder}/, which the script's table has not")
      elseif(NOT "${listed}" STREQUAL "${expected}")
        list(JOIN listed ", " l)
        list(JOIN expected ", " e)
        problem("${doc_shown}: the layering table's row ${folder}/ says '${l}', the script's table '${e}'")
      endif()
    endforeach()
    foreach(folder IN LISTS FOLDERS)
      if(NOT folder IN_LIST rows)
        problem("${doc_shown}: the layering table (section \"Layering\") has no row `${folder}/`")
      endif()
    endforeach()
  endif()
endif()

if(NOT problems STREQUAL "")
  message(FATAL_ERROR "Layering: the includes or the page do not follow the table "
                      "(tests/layering/check_layering.cmake; docs/architecture.md, \"Layering\"):\n${problems}")
endif()
list(LENGTH FOLDERS folders)
message(STATUS "layering: ${files_checked} files in ${folders} folders, ${includes_checked} includes of vct/ "
               "folders: all follow the table")
