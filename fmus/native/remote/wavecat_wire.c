/* wavecat native FMI 2.0 layer: frames between the loader and its worker (see wavecat_wire.h). */
#include "wavecat_wire.h"

#include <errno.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define MAX_FRAME (1u << 30) /* a frame longer than 1 GiB is malformed */

void wc_buf_reset(WcBuf *b) {
    b->len = 0;
    b->failed = 0;
}

void wc_buf_free(WcBuf *b) {
    free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
}

static int reserve(WcBuf *b, size_t extra) {
    if (b->failed) return 0;
    if (b->len + extra <= b->cap) return 1;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + extra) cap *= 2;
    unsigned char *grown = (unsigned char *)realloc(b->data, cap);
    if (!grown) {
        b->failed = 1;
        return 0;
    }
    b->data = grown;
    b->cap = cap;
    return 1;
}

void wc_put(WcBuf *b, const void *v, size_t n) {
    if (n && reserve(b, n)) {
        memcpy(b->data + b->len, v, n);
        b->len += n;
    }
}

void wc_put_u32(WcBuf *b, uint32_t v) { wc_put(b, &v, 4); }
void wc_put_i32(WcBuf *b, int32_t v) { wc_put(b, &v, 4); }
void wc_put_u64(WcBuf *b, uint64_t v) { wc_put(b, &v, 8); }
void wc_put_f64(WcBuf *b, double v) { wc_put(b, &v, 8); }

void wc_put_blob(WcBuf *b, const void *p, size_t n) {
    if (!p) {
        wc_put_u32(b, WC_NULL_LENGTH);
        return;
    }
    if (n >= WC_NULL_LENGTH) {
        b->failed = 1;
        return;
    }
    wc_put_u32(b, (uint32_t)n);
    wc_put(b, p, n);
}

void wc_put_str(WcBuf *b, const char *s) {
    if (!s) {
        wc_put_u32(b, WC_NULL_LENGTH);
        return;
    }
    size_t n = strlen(s);
    wc_put_u32(b, (uint32_t)(n + 1));
    wc_put(b, s, n + 1);
}

const void *wc_get(WcRd *r, size_t n) {
    if (r->failed || n > r->left) {
        r->failed = 1;
        return NULL;
    }
    const void *p = r->p;
    r->p += n;
    r->left -= n;
    return p;
}

uint32_t wc_get_u32(WcRd *r) {
    uint32_t v = 0;
    const void *p = wc_get(r, 4);
    if (p) memcpy(&v, p, 4);
    return v;
}

int32_t wc_get_i32(WcRd *r) { return (int32_t)wc_get_u32(r); }

uint64_t wc_get_u64(WcRd *r) {
    uint64_t v = 0;
    const void *p = wc_get(r, 8);
    if (p) memcpy(&v, p, 8);
    return v;
}

double wc_get_f64(WcRd *r) {
    double v = 0.0;
    const void *p = wc_get(r, 8);
    if (p) memcpy(&v, p, 8);
    return v;
}

const void *wc_get_blob(WcRd *r, size_t *n) {
    uint32_t len = wc_get_u32(r);
    *n = 0;
    if (r->failed || len == WC_NULL_LENGTH) return NULL;
    const void *p = wc_get(r, len);
    if (p) *n = len;
    return p;
}

const char *wc_get_str(WcRd *r) {
    size_t n;
    const char *s = (const char *)wc_get_blob(r, &n);
    if (s && (n == 0 || s[n - 1] != '\0')) {
        r->failed = 1;
        return NULL;
    }
    return s;
}

int wc_send(int fd, const WcBuf *b) {
    if (b->failed || b->len > MAX_FRAME) return -1;
    uint32_t n = (uint32_t)b->len;
    struct iovec parts[2] = {{&n, 4}, {b->data, b->len}};
    struct msghdr msg = {.msg_iov = parts, .msg_iovlen = 2};
    size_t total = 4 + b->len, sent = 0;
    while (sent < total) {
        ssize_t k = sendmsg(fd, &msg, MSG_NOSIGNAL);
        if (k < 0) {
            if (errno == EINTR) continue;
            return -1;
        }
        sent += (size_t)k;
        while (msg.msg_iovlen && (size_t)k >= msg.msg_iov[0].iov_len) { /* drop what was sent */
            k -= (ssize_t)msg.msg_iov[0].iov_len;
            ++msg.msg_iov;
            --msg.msg_iovlen;
        }
        if (msg.msg_iovlen && k) {
            msg.msg_iov[0].iov_base = (char *)msg.msg_iov[0].iov_base + k;
            msg.msg_iov[0].iov_len -= (size_t)k;
        }
    }
    return 0;
}

static long long now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Read exactly n bytes before the deadline (< 0: none). */
static int read_all(int fd, unsigned char *out, size_t n, long long deadline) {
    size_t got = 0;
    while (got < n) {
        if (deadline >= 0) {
            long long left = deadline - now_ms();
            if (left <= 0) return -2;
            struct pollfd p = {fd, POLLIN, 0};
            int ready = poll(&p, 1, left > 0x7fffffff ? 0x7fffffff : (int)left);
            if (ready < 0 && errno == EINTR) continue;
            if (ready < 0) return -1;
            if (ready == 0) return -2;
        }
        ssize_t k = recv(fd, out + got, n - got, 0);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return -1;
        got += (size_t)k;
    }
    return 0;
}

int wc_recv(int fd, WcBuf *b, int timeout_ms) { return wc_recv_max(fd, b, timeout_ms, MAX_FRAME); }

int wc_recv_max(int fd, WcBuf *b, int timeout_ms, size_t max) {
    long long deadline = timeout_ms < 0 ? -1 : now_ms() + timeout_ms;
    uint32_t n = 0;
    int rc = read_all(fd, (unsigned char *)&n, 4, deadline);
    if (rc) return rc;
    if (n > max || n > MAX_FRAME) return -3;
    wc_buf_reset(b);
    if (!reserve(b, n ? n : 1)) return -1;
    rc = read_all(fd, b->data, n, deadline);
    if (rc) return rc;
    b->len = n;
    return 0;
}
