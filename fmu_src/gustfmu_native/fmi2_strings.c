/* The strings an FMI 2.0 library exchanges with its host: see fmi2_strings.h. */
#include "fmi2_strings.h"

#include <string.h>

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

const char *file_uri_path(const char *uri, char *out, size_t size)
{
    const char *s = uri;
    size_t k = 0;
    if (size == 0) return "is too long";
    out[0] = '\0';
    if (s == NULL || *s == '\0') return "is empty: it must be the file: URI of the FMU's resources folder";
    if (strncmp(s, "file:", 5) != 0) return "is not a file: URI of a local folder (file:///...)";
    s += 5;
    if (strncmp(s, "//", 2) == 0) {  /* an authority: empty or localhost */
        s += 2;
        if (strncmp(s, "localhost/", 10) == 0) s += 9;
        else if (*s != '/') return "names a host other than localhost: it must be a local folder (file:///...)";
    }
    if (*s != '/') return "is not a file: URI of a local folder (file:///...)";
    if (((s[1] >= 'A' && s[1] <= 'Z') || (s[1] >= 'a' && s[1] <= 'z')) && s[2] == ':') s += 1;  /* /C:/p */
    while (*s) {
        char c = *s;
        if (c == '%') {
            int high = hex_digit(s[1]), low = high < 0 ? -1 : hex_digit(s[2]);
            if (low < 0 || (high == 0 && low == 0)) return "holds a bad %-escape (it must be %XX, not %00)";
            c = (char)(16 * high + low);
            s += 3;
        } else {
            s += 1;
        }
        if (k + 1 >= size) {
            out[0] = '\0';
            return "is too long";
        }
        out[k++] = c;
    }
    out[k] = '\0';
    return NULL;
}

void escape_percent(const char *text, char *out, size_t size)
{
    size_t i, k = 0;
    if (size == 0) return;
    for (i = 0; text[i] && k + 1 + (text[i] == '%') < size; i++) {
        if (text[i] == '%') out[k++] = '%';
        out[k++] = text[i];
    }
    out[k] = '\0';
}
