#include "viewer/cli.h"

int main(int argc, char** argv) { return unscene::run_cli(argc, argv); }
