/*
 * wavecat native FMI 2.0 layer: pure C helpers shared by the loader and the bridge (no Python, no
 * FMI calls), unit-tested by tests/native/test_wavecat_util.c.
 */
#ifndef WAVECAT_UTIL_H
#define WAVECAT_UTIL_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

/* Decode a file URI (RFC 8089: file:///p, file://localhost/p, file:/p; percent-encoded octets
   decoded, RFC 3986) to a path without trailing slash. Returns 1, or 0 with the reason in `why`. */
int wc_uri_to_path(const char *uri, char *out, size_t size, const char **why);

/* Offset of the first byte that breaks UTF-8 (RFC 3629: no overlongs, no surrogates,
   <= U+10FFFF), or -1 if `s` is valid. */
long wc_utf8_error(const unsigned char *s);

/* `text` with every '%' doubled (a printf format that prints `text`), malloc'd; NULL if out of memory. */
char *wc_escape_percent(const char *text);

/* The FMI part of a serialized FMU state: the header before the slave's own bytes.
 *
 *   "WCFMUST\0" | uint32 version | uint32 guid length | GUID bytes | int32 fmi_state,
 *   time_defined, stop_defined, terminated | double time, stop | uint64 payload length |
 *   uint32 CRC-32 | payload
 *
 * (native byte order: a state is read back by the same FMU on the same platform). The CRC-32
 * (ISO-HDLC, zlib's) covers every byte but its own four: a state that is not the bytes that were
 * serialized is refused before anything of it is read (a single-byte change always is). */
#define WC_STATE_FORMAT 3u

/* Values one fmi2Get* or fmi2Set* call may name: more is refused, in process and (before it is sent) out of
   process, with the same message (WC_TOO_MANY). */
#define WC_MAX_VALUES (1u << 24)
#define WC_TOO_MANY "%s: %s with %zu values: more than the %u one call may name"

typedef struct {
    int32_t fmi_state;
    int32_t time_defined;
    int32_t stop_defined;
    int32_t terminated;
    double time;
    double stop;
} WcStateHeader;

/* CRC-32 (ISO-HDLC: reflected 0xEDB88320, init and final xor 0xFFFFFFFF) of `n` bytes, continuing `crc`
   (0 to start): wc_crc32(0, "123456789", 9) == 0xCBF43926. */
uint32_t wc_crc32(uint32_t crc, const unsigned char *p, size_t n);

/* Bytes of the header for this GUID. */
size_t wc_header_size(const char *guid);

/* Write the header and the `payload` of `n` bytes (wc_header_size(guid) + n bytes in all) to `out`, with the
   CRC-32 of both. */
void wc_header_write(unsigned char *out, const char *guid, const WcStateHeader *h, const void *payload, uint64_t n);

/* Read and check a state of `size` bytes in all: NULL on success (the header in `h`, the payload
   at `in + *offset`, `size - *offset` bytes), else what is wrong, written to `why`. */
const char *wc_header_read(const unsigned char *in, size_t size, const char *guid, WcStateHeader *h, size_t *offset,
                           char *why, size_t why_size);

/* The live handles of one kind (the bridge's instances, the out-of-process ones), safe from any thread: a handle
   the host freed, or never got, is found in no set and never dereferenced. The count is read without the lock
   first, so a set that holds nothing costs one load (an in-process host asking the out-of-process set). */
typedef struct {
    pthread_mutex_t lock;
    const void **items;
    size_t n, cap;
} WcLive;
#define WC_LIVE_INIT {PTHREAD_MUTEX_INITIALIZER, NULL, 0, 0}

/* Add `p`: 1, or 0 when out of memory (nothing changed). */
int wc_live_add(WcLive *set, const void *p);
/* Remove `p`: whether it was there. */
int wc_live_remove(WcLive *set, const void *p);
/* Whether `p` is in the set (NULL never is). */
int wc_live_has(WcLive *set, const void *p);

#endif
