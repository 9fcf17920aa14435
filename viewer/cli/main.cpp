#include "viewer/cli/cli.h"

int main(int argc, char** argv) { return unscene::run_cli(argc, argv); }
