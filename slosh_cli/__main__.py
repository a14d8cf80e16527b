from slosh_cli.cli.main import main

main()
