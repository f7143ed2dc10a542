from vhip_wbc.cli import main

raise SystemExit(main())
