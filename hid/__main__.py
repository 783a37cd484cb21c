from hid.cli.main import main

main()
