/* wavecat native FMI 2.0 layer: pure C helpers (see wavecat_util.h). */
#include "wavecat_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static int hexval(int ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

int wc_uri_to_path(const char *uri, char *out, size_t size, const char **why) {
    if (!uri) {
        *why = "resourceLocation is NULL";
        return 0;
    }
    if (strncasecmp(uri, "file:", 5) != 0) {
        *why = "it is not a file URI (file:///path)";
        return 0;
    }
    const char *p = uri + 5;
    if (p[0] == '/' && p[1] == '/') { /* an authority: empty or localhost */
        p += 2;
        const char *slash = strchr(p, '/');
        size_t auth = slash ? (size_t)(slash - p) : strlen(p);
        if (!(auth == 0 || (auth == 9 && strncasecmp(p, "localhost", 9) == 0))) {
            *why = "its host is neither empty nor localhost (only local files can be read)";
            return 0;
        }
        p += auth;
    }
    if (p[0] != '/') {
        *why = "its path is not absolute";
        return 0;
    }
    size_t n = 0;
    for (; *p; ++p) {
        unsigned char ch = (unsigned char)*p;
        if (ch == '?' || ch == '#') {
            *why = "it has a query or fragment ('?' or '#' must be percent-encoded in a path)";
            return 0;
        }
        if (ch == '%') {
            int hi = hexval((unsigned char)p[1]), lo = hi >= 0 ? hexval((unsigned char)p[2]) : -1;
            if (hi < 0 || lo < 0) {
                *why = "it has a '%' that is not followed by two hexadecimal digits";
                return 0;
            }
            ch = (unsigned char)(hi * 16 + lo);
            if (ch == 0) {
                *why = "it encodes a NUL byte (%00)";
                return 0;
            }
            p += 2;
        } else if (ch < 0x20 || ch == 0x7f) {
            *why = "it contains a control character";
            return 0;
        }
        if (n + 1 >= size) {
            *why = "its path is longer than this FMU accepts (4095 bytes)";
            return 0;
        }
        out[n++] = (char)ch;
    }
    while (n > 1 && out[n - 1] == '/') --n;
    out[n] = '\0';
    return 1;
}

long wc_utf8_error(const unsigned char *s) {
    const unsigned char *p = s;
    while (*p) {
        unsigned char b = *p;
        int len;
        unsigned int cp;
        if (b < 0x80) {
            ++p;
            continue;
        } else if ((b & 0xE0) == 0xC0) {
            len = 2;
            cp = b & 0x1F;
        } else if ((b & 0xF0) == 0xE0) {
            len = 3;
            cp = b & 0x0F;
        } else if ((b & 0xF8) == 0xF0) {
            len = 4;
            cp = b & 0x07;
        } else {
            return (long)(p - s);
        }
        for (int k = 1; k < len; ++k) {
            if ((p[k] & 0xC0) != 0x80) return (long)(p - s);
            cp = (cp << 6) | (p[k] & 0x3F);
        }
        if ((len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000) || cp > 0x10FFFF ||
            (cp >= 0xD800 && cp <= 0xDFFF))
            return (long)(p - s);
        p += len;
    }
    return -1;
}

char *wc_escape_percent(const char *text) {
    size_t n = 0;
    for (const char *p = text; *p; ++p) n += (*p == '%') ? 2 : 1;
    char *out = (char *)malloc(n + 1);
    if (!out) return NULL;
    char *q = out;
    for (const char *p = text; *p; ++p) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = '\0';
    return out;
}

/* ---- the serialized state's header ----------------------------------------------------------- */

static const char MAGIC[8] = {'W', 'C', 'F', 'M', 'U', 'S', 'T', '\0'};
#define FIXED_SIZE (8 + 4 + 4 + 4 * 4 + 2 * 8 + 8 + 4)
#define CRC_FROM_END 4 /* the CRC's offset before the payload */

uint32_t wc_crc32(uint32_t crc, const unsigned char *p, size_t n) {
    static uint32_t table[256];
    static int ready = 0;
    if (!ready) { /* idempotent: two threads that race here write the same table */
        for (uint32_t i = 0; i < 256; ++i) {
            uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            table[i] = c;
        }
        ready = 1;
    }
    crc = ~crc;
    for (size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

size_t wc_header_size(const char *guid) { return FIXED_SIZE + strlen(guid); }

static unsigned char *put(unsigned char *p, const void *v, size_t n) {
    memcpy(p, v, n);
    return p + n;
}

/* The CRC of a state of `size` bytes whose header is `head` bytes: every byte but the CRC's own. */
static uint32_t state_crc(const unsigned char *in, size_t head, size_t size) {
    uint32_t crc = wc_crc32(0, in, head - CRC_FROM_END);
    return wc_crc32(crc, in + head, size - head);
}

void wc_header_write(unsigned char *out, const char *guid, const WcStateHeader *h, const void *payload, uint64_t n) {
    uint32_t version = WC_STATE_FORMAT, glen = (uint32_t)strlen(guid), zero = 0;
    int32_t ints[4] = {h->fmi_state, h->time_defined, h->stop_defined, h->terminated};
    double reals[2] = {h->time, h->stop};
    unsigned char *p = put(out, MAGIC, sizeof MAGIC);
    p = put(p, &version, 4);
    p = put(p, &glen, 4);
    p = put(p, guid, glen);
    p = put(p, ints, sizeof ints);
    p = put(p, reals, sizeof reals);
    p = put(p, &n, 8);
    unsigned char *crc_at = p;
    p = put(p, &zero, 4);
    if (n) memcpy(p, payload, (size_t)n);
    size_t head = (size_t)(p - out);
    uint32_t crc = state_crc(out, head, head + (size_t)n);
    memcpy(crc_at, &crc, 4);
}

const char *wc_header_read(const unsigned char *in, size_t size, const char *guid, WcStateHeader *h, size_t *offset,
                           char *why, size_t why_size) {
    if (size < 16 || memcmp(in, MAGIC, 7) != 0) {
        snprintf(why, why_size, "%zu bytes that are not a serialized wavecat FMU state", size);
        return why;
    }
    uint32_t version, glen;
    memcpy(&version, in + 8, 4);
    memcpy(&glen, in + 12, 4);
    if (in[7] != '\0' || version != WC_STATE_FORMAT) {
        snprintf(why, why_size, "a state of serialization format %u (this FMU reads format %u)",
                 in[7] == '\0' ? version : 1u, WC_STATE_FORMAT);
        return why;
    }
    if (glen > size - 16 || size - 16 - glen < FIXED_SIZE - 16) {
        snprintf(why, why_size, "%zu bytes: a truncated state (its GUID alone is %u bytes)", size, glen);
        return why;
    }
    size_t mine = strlen(guid);
    if (glen != mine || memcmp(in + 16, guid, mine) != 0) {
        char shown[4 * 200 + 1]; /* its GUID as printable ASCII (a damaged one's other bytes as \xNN) */
        size_t k = 0;
        for (uint32_t i = 0; i < glen && i < 200; ++i) {
            unsigned char b = in[16 + i];
            if (b >= 0x20 && b < 0x7F && b != '%')
                shown[k++] = (char)b;
            else
                k += (size_t)snprintf(shown + k, sizeof shown - k, "\\x%02x", b);
        }
        shown[k] = '\0';
        snprintf(why, why_size, "a state of another FMU (GUID '%s', this FMU's is '%s')", shown, guid);
        return why;
    }
    const unsigned char *p = in + 16 + glen;
    int32_t ints[4];
    double reals[2];
    uint64_t payload;
    memcpy(ints, p, sizeof ints);
    memcpy(reals, p + sizeof ints, sizeof reals);
    memcpy(&payload, p + sizeof ints + sizeof reals, 8);
    size_t head = FIXED_SIZE + glen;
    if (payload != size - head) {
        snprintf(why, why_size, "%zu bytes, but its header announces %llu bytes of state after %zu bytes of header",
                 size, (unsigned long long)payload, head);
        return why;
    }
    uint32_t crc;
    memcpy(&crc, in + head - CRC_FROM_END, 4);
    uint32_t want = state_crc(in, head, size);
    if (crc != want) {
        snprintf(why, why_size, "a state whose CRC-32 0x%08x is not its bytes' 0x%08x: not the bytes that were "
                 "serialized (changed or damaged since)", crc, want);
        return why;
    }
    if (!(isfinite(reals[0]) && isfinite(reals[1])) || (ints[1] != 0 && ints[1] != 1) ||
        (ints[2] != 0 && ints[2] != 1) || (ints[3] != 0 && ints[3] != 1)) {
        snprintf(why, why_size, "a corrupted header (times or flags out of range)");
        return why;
    }
    h->fmi_state = ints[0];
    h->time_defined = ints[1];
    h->stop_defined = ints[2];
    h->terminated = ints[3];
    h->time = reals[0];
    h->stop = reals[1];
    *offset = head;
    return NULL;
}

int wc_live_add(WcLive *set, const void *p) {
    int ok = 1;
    pthread_mutex_lock(&set->lock);
    if (set->n == set->cap) {
        size_t cap = set->cap ? 2 * set->cap : 16;
        const void **grown = (const void **)realloc((void *)set->items, cap * sizeof *grown);
        if (grown) set->items = grown, set->cap = cap;
        else ok = 0;
    }
    if (ok) set->items[set->n] = p, __atomic_store_n(&set->n, set->n + 1, __ATOMIC_RELEASE);
    pthread_mutex_unlock(&set->lock);
    return ok;
}

int wc_live_remove(WcLive *set, const void *p) {
    int found = 0;
    pthread_mutex_lock(&set->lock);
    for (size_t i = 0; i < set->n && !found; ++i)
        if (set->items[i] == p) {
            set->items[i] = set->items[set->n - 1];
            __atomic_store_n(&set->n, set->n - 1, __ATOMIC_RELEASE);
            found = 1;
        }
    pthread_mutex_unlock(&set->lock);
    return found;
}

int wc_live_has(WcLive *set, const void *p) {
    if (!p || __atomic_load_n(&set->n, __ATOMIC_ACQUIRE) == 0) return 0;
    int found = 0;
    pthread_mutex_lock(&set->lock);
    for (size_t i = 0; i < set->n && !found; ++i) found = set->items[i] == p;
    pthread_mutex_unlock(&set->lock);
    return found;
}
