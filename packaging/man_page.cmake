# cmake -DPROGRAM=BIN -DNAME=dot3 -DSECTIONS="--help;render --help;..." -DVERSION=V -DOUT=FILE
#       -P man_page.cmake
# Writes a man page (roff) made of the program's own --help texts, so the page says exactly what
# the binary says: the first --help line becomes NAME, each help text a section, preformatted.
foreach(var PROGRAM NAME SECTIONS VERSION OUT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "man_page.cmake: -D${var}= is required")
  endif()
endforeach()

# roff reads a line starting with '.' or ' as a request and \ as an escape.
function(roff_escape text out_var)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  set(${out_var} "${text}" PARENT_SCOPE)
endfunction()

string(TOUPPER "${NAME}" title)
# string(TIMESTAMP) honours SOURCE_DATE_EPOCH, so a reproducible package build gets a fixed date.
string(TIMESTAMP date "%Y-%m-%d" UTC)
set(page ".TH ${title} 1 \"${date}\" \"${NAME} ${VERSION}\" \"User Commands\"\n")
set(first TRUE)
foreach(section IN LISTS SECTIONS)
  separate_arguments(args UNIX_COMMAND "${section}")
  execute_process(COMMAND "${PROGRAM}" ${args} OUTPUT_VARIABLE help RESULT_VARIABLE status
                  ERROR_VARIABLE help_err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "${PROGRAM} ${section} failed (${status}): ${help_err}")
  endif()
  string(REGEX REPLACE "\n+$" "" help "${help}")
  if(first)
    # "dot3: render, fix and check ..." -> NAME section "dot3 \- render, fix and check ..."
    string(REGEX MATCH "^[^\n]*" summary "${help}")
    string(REGEX REPLACE "^[^:]*: *" "" summary "${summary}")
    string(REGEX REPLACE "\\.$" "" summary "${summary}")
    roff_escape("${summary}" summary)
    string(APPEND page ".SH NAME\n${NAME} \\- ${summary}\n.SH DESCRIPTION\n")
    set(first FALSE)
  else()
    string(TOUPPER "${section}" heading)
    string(REPLACE " --HELP" "" heading "${heading}")
    string(APPEND page ".SH ${NAME} ${heading}\n")
  endif()
  roff_escape("${help}" help)
  string(APPEND page ".nf\n${help}\n.fi\n")
endforeach()
file(WRITE "${OUT}" "${page}")
