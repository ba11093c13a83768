/* facetoon serve: in-memory sessions with a limit and LRU eviction. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>

#include "sessions.h"

struct ft_srv_session {
    char id[FT_SRV_ID_LEN + 1];
    void *data;
    int refs;                 /* requests holding it (guarded by the store) */
    int in_table;             /* still reachable by id */
    atomic_int cancelled;
    uint64_t last_used;       /* store tick of the last acquire */
    pthread_mutex_t lock;     /* the object's lock */
    ft_srv_session *next;     /* table list */
};

struct ft_srv_store {
    pthread_mutex_t mu;
    ft_srv_session *head;
    int count, max;
    uint64_t tick;
    ft_srv_destroy_fn destroy;
};

ft_srv_store *ft_srv_store_create(int max_sessions, ft_srv_destroy_fn destroy)
{
    ft_srv_store *st;
    if (max_sessions < 1)
        return NULL;
    st = calloc(1, sizeof *st);
    if (!st)
        return NULL;
    pthread_mutex_init(&st->mu, NULL);
    st->max = max_sessions;
    st->destroy = destroy;
    return st;
}

static void ft__session_free(ft_srv_store *st, ft_srv_session *s)
{
    if (st->destroy)
        st->destroy(s->data);
    pthread_mutex_destroy(&s->lock);
    free(s);
}

void ft_srv_store_destroy(ft_srv_store *st)
{
    ft_srv_session *s, *n;
    if (!st)
        return;
    for (s = st->head; s; s = n) {
        n = s->next;
        ft__session_free(st, s);
    }
    pthread_mutex_destroy(&st->mu);
    free(st);
}

static int ft__new_id(char *id)
{
    static const char hex[] = "0123456789abcdef";
    unsigned char b[FT_SRV_ID_LEN / 2];
    size_t got = 0;
    int i;
    while (got < sizeof b) {
        ssize_t r = getrandom(b + got, sizeof b - got, 0);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        got += (size_t)r;
    }
    for (i = 0; i < (int)sizeof b; i++) {
        id[2 * i] = hex[b[i] >> 4];
        id[2 * i + 1] = hex[b[i] & 15];
    }
    id[FT_SRV_ID_LEN] = '\0';
    return 0;
}

/* Unlink s from the table (mu held); frees it when nobody holds it. */
static void ft__unlink(ft_srv_store *st, ft_srv_session *s)
{
    ft_srv_session **pp;
    for (pp = &st->head; *pp; pp = &(*pp)->next)
        if (*pp == s) {
            *pp = s->next;
            break;
        }
    s->next = NULL;
    s->in_table = 0;
    atomic_store(&s->cancelled, 1);
    st->count--;
    if (s->refs == 0)
        ft__session_free(st, s);
}

int ft_srv_store_add(ft_srv_store *st, void *data, char *id, int *evicted,
                     ft_srv_session **held)
{
    ft_srv_session *s, *lru = NULL, *p;
    if (evicted)
        *evicted = 0;
    if (held)
        *held = NULL;
    s = calloc(1, sizeof *s);
    if (!s)
        return FT_SRV_ADD_NOMEM;
    if (ft__new_id(s->id) != 0) {
        free(s);
        return FT_SRV_ADD_NOMEM;
    }
    pthread_mutex_init(&s->lock, NULL);
    s->data = data;
    s->in_table = 1;
    pthread_mutex_lock(&st->mu);
    if (st->count >= st->max) {
        for (p = st->head; p; p = p->next)
            if (p->refs == 0 && (!lru || p->last_used < lru->last_used))
                lru = p;
        if (!lru) {
            pthread_mutex_unlock(&st->mu);
            pthread_mutex_destroy(&s->lock);
            free(s);
            return FT_SRV_ADD_BUSY;
        }
        ft__unlink(st, lru);
        if (evicted)
            *evicted = 1;
    }
    s->last_used = ++st->tick;
    if (held) {
        s->refs = 1;
        *held = s;
    }
    s->next = st->head;
    st->head = s;
    st->count++;
    memcpy(id, s->id, FT_SRV_ID_LEN + 1);
    pthread_mutex_unlock(&st->mu);
    return FT_SRV_ADD_OK;
}

ft_srv_session *ft_srv_store_acquire(ft_srv_store *st, const char *id)
{
    ft_srv_session *s;
    if (!id || strlen(id) != FT_SRV_ID_LEN)
        return NULL;
    pthread_mutex_lock(&st->mu);
    for (s = st->head; s; s = s->next)
        if (memcmp(s->id, id, FT_SRV_ID_LEN) == 0)
            break;
    if (s) {
        s->refs++;
        s->last_used = ++st->tick;
    }
    pthread_mutex_unlock(&st->mu);
    return s;
}

void ft_srv_store_release(ft_srv_store *st, ft_srv_session *s)
{
    if (!s)
        return;
    pthread_mutex_lock(&st->mu);
    s->refs--;
    if (s->refs == 0 && !s->in_table)
        ft__session_free(st, s);
    pthread_mutex_unlock(&st->mu);
}

int ft_srv_store_remove(ft_srv_store *st, const char *id)
{
    ft_srv_session *s;
    if (!id || strlen(id) != FT_SRV_ID_LEN)
        return -1;
    pthread_mutex_lock(&st->mu);
    for (s = st->head; s; s = s->next)
        if (memcmp(s->id, id, FT_SRV_ID_LEN) == 0)
            break;
    if (s)
        ft__unlink(st, s);
    pthread_mutex_unlock(&st->mu);
    return s ? 0 : -1;
}

int ft_srv_store_count(ft_srv_store *st)
{
    int n;
    pthread_mutex_lock(&st->mu);
    n = st->count;
    pthread_mutex_unlock(&st->mu);
    return n;
}

void *ft_srv_session_data(ft_srv_session *s)
{
    return s->data;
}

int ft_srv_session_lock(ft_srv_session *s, int timeout_ms)
{
    struct timespec ts;
    int r;
    clock_gettime(CLOCK_REALTIME, &ts);
    ts.tv_sec += timeout_ms / 1000;
    ts.tv_nsec += (long)(timeout_ms % 1000) * 1000000L;
    if (ts.tv_nsec >= 1000000000L) {
        ts.tv_sec++;
        ts.tv_nsec -= 1000000000L;
    }
    do
        r = pthread_mutex_timedlock(&s->lock, &ts);
    while (r == EINTR);
    return r == 0 ? 0 : -1;
}

void ft_srv_session_unlock(ft_srv_session *s)
{
    pthread_mutex_unlock(&s->lock);
}

int ft_srv_session_cancelled(const ft_srv_session *s)
{
    return atomic_load(&((ft_srv_session *)s)->cancelled);
}
