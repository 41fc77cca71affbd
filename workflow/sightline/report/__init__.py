"""Report writers: great-tables HTML tables with CSV twins, matplotlib figures, index page."""
