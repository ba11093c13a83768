/* The allocator underneath an allocation-failure test's malloc interposer
 * (test_alloc_loaders.c, test_alloc_encoders.c): the sanitizer runtime's
 * when the program has one, glibc's otherwise. Both export these names, so
 * no dlsym is needed (it would allocate during the sanitizer's start-up).
 * The choice is made at run time: with -DFT_FUZZ=ON only the library is
 * compiled with -fsanitize, the tests are not, yet the runtime is linked
 * in. */
#ifndef FT_TEST_ALLOC_H
#define FT_TEST_ALLOC_H

#include <stddef.h>

void *__interceptor_malloc(size_t) __attribute__((weak));
void *__interceptor_calloc(size_t, size_t) __attribute__((weak));
void *__interceptor_realloc(void *, size_t) __attribute__((weak));
void __interceptor_free(void *) __attribute__((weak));
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void __libc_free(void *);

#define real_malloc (__interceptor_malloc ? __interceptor_malloc : __libc_malloc)
#define real_calloc (__interceptor_calloc ? __interceptor_calloc : __libc_calloc)
#define real_realloc (__interceptor_realloc ? __interceptor_realloc : __libc_realloc)
#define real_free (__interceptor_free ? __interceptor_free : __libc_free)

/* The interposer runs before the sanitizer has mapped its shadow memory
 * (its start-up frees memory), so it must not be instrumented. */
#if defined(__SANITIZE_THREAD__)
#define NOASAN __attribute__((no_sanitize_thread))
#else
#define NOASAN __attribute__((no_sanitize_address))
#endif

#endif
