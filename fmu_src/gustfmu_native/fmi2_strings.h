/*
 * The strings an FMI 2.0 library exchanges with its host, shared by the native FMU's glue
 * (fmi2_glue.c) and the pythonfmu FMU's guard (gustfmu/pythonfmu_guard.c):
 *
 * - the resource location of fmi2Instantiate, a file: URI (FMI 2.0, section 2.1.6; RFC 8089);
 * - log messages, which the host's logger takes as a format string (FMI 2.0, section 2.1.5).
 */
#ifndef FMI2_STRINGS_H
#define FMI2_STRINGS_H

#include <stddef.h>

/* The local path of the file: URI `uri` into `out` (of `size` bytes): file:///p, file://localhost/p
   and file:/p name /p (scheme and host in any case); on Windows file:///C:/p and file://C:/p name C:/p
   (a drive letter keeps no leading slash); each %XX is decoded. NULL, or why `uri` names no local path
   (to follow "the resource location <uri>"), with `out` empty: NULL or empty, not a file: URI, a host
   other than localhost, no absolute path, a bad %-escape or %00, too long. */
const char *file_uri_path(const char *uri, char *out, size_t size);

/* `text` into `out` (of `size` bytes) with every '%' doubled, as a logger's format string prints
   it; cut at a whole character where `out` is too small. */
void escape_percent(const char *text, char *out, size_t size);

#endif
