// coseek: one executable, one subcommand per job (apps/cmd_*.cpp).
namespace coseek::app {
int run_main(int argc, char** argv);
}

int main(int argc, char** argv) { return coseek::app::run_main(argc, argv); }
