/* Minimal libfacetoon program: load an image, save it as PNG.
 *   cc load_and_save.c $(pkg-config --cflags --libs facetoon) */
#include <stdio.h>

#include <facetoon/facetoon.h>

int main(int argc, char **argv)
{
    ft_image *img = NULL;
    ft_status st;
    if (argc != 3) {
        fprintf(stderr, "usage: %s IN OUT.png\n", argv[0]);
        return 2;
    }
    st = ft_image_load(argv[1], NULL, &img);
    if (st == FT_OK)
        st = ft_image_save_png(img, argv[2]);
    ft_image_destroy(img);
    if (st != FT_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], ft_strerror(st));
        return 1;
    }
    printf("libfacetoon %s: wrote %s\n", ft_version(), argv[2]);
    return 0;
}
