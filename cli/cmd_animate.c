/* facetoon animate: placeholder until its issue lands. */
#include "cli.h"

int ft_cmd_animate(int argc, char **argv)
{
    (void)argc;
    return ft_cli_fail(argv[0], "not available in this build yet");
}
