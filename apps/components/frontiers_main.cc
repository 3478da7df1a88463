#include "glocal/app/component.h"

int main(int argc, char** argv) { return glocal::app::ComponentMain("frontiers", argc, argv); }
