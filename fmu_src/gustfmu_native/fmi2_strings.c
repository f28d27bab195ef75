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

static int starts_with_folded(const char *s, const char *prefix)
{   /* `s` begins with the lower-case `prefix`, in any case (URI schemes and hosts are case-insensitive) */
    for (; *prefix; s++, prefix++) {
        char c = (*s >= 'A' && *s <= 'Z') ? (char)(*s - 'A' + 'a') : *s;
        if (c != *prefix) return 0;
    }
    return 1;
}

#ifdef _WIN32
static int is_drive(const char *s)
{   /* "C:" followed by '/' or the end */
    return ((s[0] >= 'A' && s[0] <= 'Z') || (s[0] >= 'a' && s[0] <= 'z')) && s[1] == ':' && (s[2] == '/' || !s[2]);
}
#endif

const char *file_uri_path(const char *uri, char *out, size_t size)
{
    const char *s = uri;
    size_t k = 0;
    if (size == 0) return "is too long";
    out[0] = '\0';
    if (s == NULL || *s == '\0') return "is empty: it must be the file: URI of the FMU's resources folder";
    if (!starts_with_folded(s, "file:")) return "is not a file: URI of a local folder (file:///...)";
    s += 5;
    if (s[0] == '/' && s[1] == '/') {  /* an authority: empty or localhost (or, on Windows, a drive letter) */
        const char *authority = s + 2, *end = strchr(authority, '/');
        size_t length = end ? (size_t)(end - authority) : strlen(authority);
        if (length == 9 && starts_with_folded(authority, "localhost")) s = authority + 9;
        else if (length == 0) s = authority;
#ifdef _WIN32
        else if (length == 2 && is_drive(authority)) s = authority - 1;  /* file://C:/p, as some hosts send */
#endif
        else return "names a host other than localhost: it must be a local folder (file:///...)";
    }
    if (*s != '/') return "names no absolute path: it must be the file: URI of a local folder (file:///...)";
#ifdef _WIN32
    if (is_drive(s + 1)) s += 1;  /* file:///C:/p names C:/p: a drive letter keeps no leading slash */
#endif
    while (*s) {
        char c = *s;
        if (c == '%') {
            int high = hex_digit(s[1]), low = high < 0 ? -1 : hex_digit(s[2]);
            if (low < 0 || (high == 0 && low == 0)) {
                out[0] = '\0';
                return "holds a bad %-escape (it must be %XX, not %00)";
            }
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
