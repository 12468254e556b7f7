# cmake -DPDFLATEX=... -DTEXINPUTS=... -DTEX=<main.tex> -P run_pdflatex.cmake
# Builds the PDF in the current directory from scratch: the auxiliary files of earlier builds
# are removed first and pdflatex runs until the cross references are stable (at most five
# passes), so the same sources always give the same PDF, whatever was built before.
# pdflatex's chatter is kept out of the build log; on failure the errors (file:line: lines and
# '!' lines) and the log's tail are printed.
set(ENV{TEXINPUTS} "${TEXINPUTS}")
set(ENV{max_print_line} 1000)  # unwrapped lines, so errors are matched whole
get_filename_component(stem "${TEX}" NAME_WE)
file(REMOVE ${stem}.aux ${stem}.toc ${stem}.out ${stem}.lof ${stem}.lot)
foreach(pass RANGE 1 5)
  execute_process(
    COMMAND ${PDFLATEX} -interaction=nonstopmode -halt-on-error -file-line-error ${TEX}
    OUTPUT_VARIABLE out ERROR_VARIABLE out RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE "\n" ";" lines "${out}")
    set(errors "")
    foreach(line IN LISTS lines)
      if(line MATCHES "^!|:[0-9]+: ")
        string(APPEND errors "  ${line}\n")
      endif()
    endforeach()
    string(LENGTH "${out}" n)
    if(n GREATER 3000)
      math(EXPR start "${n} - 3000")
      string(SUBSTRING "${out}" ${start} -1 out)
    endif()
    message(FATAL_ERROR "pdflatex failed on ${TEX} (exit ${rc}, pass ${pass}).\nErrors:\n${errors}\nEnd of output:\n${out}")
  endif()
  # The first pass has no table of contents yet; later passes stop once nothing moved.
  if(pass GREATER 1 AND NOT out MATCHES "Rerun to get|may have changed")
    break()
  endif()
endforeach()
if(out MATCHES "Rerun to get|may have changed")
  message(FATAL_ERROR "pdflatex: cross references of ${TEX} did not settle in 5 passes")
endif()
# Unresolved numbers and figures are expected before the studies have run; say so once.
string(REGEX MATCHALL "cwm Warning: [^\n]*" notes "${out}")
list(LENGTH notes n_notes)
if(n_notes GREATER 0)
  message(STATUS "paper: ${n_notes} cwm note(s) about results not yet generated (see cwm.log)")
endif()
